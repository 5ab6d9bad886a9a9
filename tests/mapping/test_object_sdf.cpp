#include "opo/mapping/object_sdf.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "opo/core/geometry.h"
#include "support/test_camera.h"
#include "support/record.h"

namespace opo {
namespace {
using test::look_at;

constexpr double kExtentTolM = 0.05;  // 2.5 voxels
constexpr double kDeg = kPi / 180.0;
// Yaw of a box's faces from its fused SDF's normals: measured 0.02 degrees off for the partial
// view below, where the smallest footprint of the same points is 0.38 degrees off (and the
// field's gradient, taken as the normal, 4 degrees).
constexpr double kFaceYawTolRad = 0.3 * kDeg;
// Lopsided scatter beside a face's normals: the mode stays on the face, the window's mean does
// not (measured: 0.06 against 0.58 degrees off).
constexpr double kModeTolRad = 0.1 * kDeg;
constexpr double kMeanDraggedRad = 0.4 * kDeg;
// A face seen once at 1 m and ten times at 5 m (Kinect noise 1.4e-3 z^2: 3.5 cm): RMS error of
// the fused distances next to the face. Measured 2.4 mm fused by inverse variance, 11.2 mm with
// equal weights.
constexpr double kFusedFaceRmsM = 0.004;
constexpr double kEqualWeightsRmsM = 0.008;
// A thin object keeps enough surface voxels to be fitted from its SDF (ObjectMapConfig's
// min_surface_points). Measured: 236; 8 with the centre ray alone as the free-space test.
constexpr std::size_t kMinThinSurfaceVoxels = 200;

// Depth image of a gravity-aligned box (and a floor at z = 0) by ray casting; mask = box pixels.
void render(const GravityBox& box, const PinholeCamera& K, const Eigen::Isometry3d& T_wc, DepthImage* depth,
            std::vector<std::uint8_t>* mask) {
  depth->width = K.width;
  depth->height = K.height;
  depth->depth_m.assign(K.width * K.height, 0.0f);
  mask->assign(K.width * K.height, 0);
  // The slab test in the box frame (the ray's parameter t is the same in both frames).
  const Eigen::Matrix3d R_bw = box.rotation().transpose();
  const Eigen::Vector3d lo = -0.5 * box.extent, hi = 0.5 * box.extent;
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) {
      const Eigen::Vector3d dc = K.backproject({u + 0.5, v + 0.5}, 1.0);
      const Eigen::Vector3d d = T_wc.linear() * dc, o = T_wc.translation();
      const Eigen::Vector3d db = R_bw * d, ob = R_bw * (o - box.center);
      double t0 = 0, t1 = 1e9;
      for (int k = 0; k < 3; ++k) {
        const double a = (lo[k] - ob[k]) / db[k], b = (hi[k] - ob[k]) / db[k];
        t0 = std::max(t0, std::min(a, b));
        t1 = std::min(t1, std::max(a, b));
      }
      double t = 1e9;
      bool on_box = false;
      if (t0 < t1) {
        t = t0;
        on_box = true;
      }
      if (d.z() < 0) {
        const double tf = -o.z() / d.z();
        if (tf < t) {
          t = tf;
          on_box = false;
        }
      }
      if (t < 8.0) {
        depth->depth_m[v * K.width + u] = static_cast<float>(t);  // dc has z = 1: t is the axial depth
        (*mask)[v * K.width + u] = on_box;
      }
    }
}

// Integrates n views on a circle of radius 1.8 m around the box, 0.9 m above its centre,
// the first at azimuth phase_rad, each looking at the centre.
void integrate_views_around(const GravityBox& truth, const PinholeCamera& K, int n, double phase_rad, ObjectSdf* sdf) {
  DepthImage depth;
  std::vector<std::uint8_t> mask;
  for (int k = 0; k < n; ++k) {
    const double a = 2 * kPi * k / n + phase_rad;
    const Eigen::Vector3d eye = truth.center + Eigen::Vector3d(1.8 * std::cos(a), 1.8 * std::sin(a), 0.9);
    const Eigen::Isometry3d T = look_at(eye, truth.center);
    render(truth, K, T, &depth, &mask);
    sdf->integrate(depth, mask, K, T);
  }
}

TEST(ObjectSdf, FitsABoxSeenFromAroundIt) {
  GravityBox truth;
  truth.center = {2.0, 0.0, 0.25};
  truth.extent = {0.6, 0.4, 0.5};
  const PinholeCamera K{262.5, 262.5, 160, 120, 320, 240};
  // First estimate: a rough box (as from the first frame's points).
  GravityBox first = truth;
  first.extent *= 0.7;
  ObjectSdf sdf(first, 0.02, 0.06, 0.4);
  integrate_views_around(truth, K, 12, 0.0, &sdf);
  GravityBox box;
  Ellipsoid ell;
  sdf.fit(&box, &ell);
  EXPECT_LT((box.center - truth.center).norm(), kExtentTolM);
  // Yaw is modulo 90 degrees for a box: compare sorted footprint extents.
  Eigen::Vector2d fe(box.extent.x(), box.extent.y()), te(truth.extent.x(), truth.extent.y());
  if (fe.x() < fe.y()) std::swap(fe.x(), fe.y());
  EXPECT_NEAR(fe.x(), te.x(), kExtentTolM);
  EXPECT_NEAR(fe.y(), te.y(), kExtentTolM);
  EXPECT_NEAR(box.extent.z(), truth.extent.z(), kExtentTolM);
  // The fitted ellipsoid lies between the inscribed and the circumscribed one.
  for (int k = 0; k < 3; ++k) {
    EXPECT_GE(ell.radii[k], 0.45 * box.extent[k] * 0.9);
    EXPECT_LE(ell.radii[k], 0.5 * std::sqrt(3.0) * box.extent[k]);
  }
  // Space in front of a face is free; the box centre is not.
  EXPECT_TRUE(sdf.observed_free(truth.center + Eigen::Vector3d(0.5, 0, 0)));
  EXPECT_FALSE(sdf.observed_free(truth.center));
}

TEST(ObjectSdf, AThinObjectKeepsItsSurfaceVoxels) {
  // A vase-thin box (3 voxels across) seen from around at 1.8 m: the ray through a surface
  // voxel's centre often misses the object and sees the floor behind it; counted as free, the
  // voxel is emptied. A voxel counts as free only when its whole image footprint misses the
  // object.
  GravityBox truth;
  truth.center = {2.0, 0.0, 0.2};
  truth.extent = {0.06, 0.06, 0.4};
  const PinholeCamera K{525.0, 525.0, 320, 240, 640, 480};
  ObjectSdf sdf(truth, 0.02, 0.06, 0.4);
  integrate_views_around(truth, K, 24, 0.1, &sdf);
  const std::size_t n = sdf.surface_points().size();
  test::record("summary", "thin box: %zu surface voxels\n", n);
  EXPECT_GE(n, kMinThinSurfaceVoxels);
  GravityBox box;
  Ellipsoid ell;
  sdf.fit(&box, &ell);
  EXPECT_NEAR(box.extent.z(), truth.extent.z(), kExtentTolM);
  EXPECT_LT(std::max(box.extent.x(), box.extent.y()), truth.extent.x() + kExtentTolM);
}

TEST(ObjectSdf, SeenFromOneSideTheFitStaysBounded) {
  GravityBox truth;
  truth.center = {2.0, 0.0, 0.25};
  truth.extent = {0.6, 0.4, 0.5};
  const PinholeCamera K{262.5, 262.5, 160, 120, 320, 240};
  ObjectSdf sdf(truth, 0.02, 0.06, 0.4);
  DepthImage depth;
  std::vector<std::uint8_t> mask;
  const Eigen::Isometry3d T = look_at(Eigen::Vector3d(0.3, 0.0, 0.9), truth.center);  // front only
  render(truth, K, T, &depth, &mask);
  sdf.integrate(depth, mask, K, T);
  sdf.integrate(depth, mask, K, T);
  GravityBox box;
  Ellipsoid ell;
  sdf.fit(&box, &ell);
  // Only the front face and the top are seen: the box cannot be larger than the truth.
  EXPECT_LE(box.extent.maxCoeff(), truth.extent.maxCoeff() + kExtentTolM);
  EXPECT_LE(ell.radii.maxCoeff(), truth.extent.maxCoeff());
}

// Angle between two yaws of a box, modulo a quarter turn.
double quarter_turn_diff(double a, double b) { return std::abs(std::remainder(a - b, 0.5 * kPi)); }

TEST(DominantNormalYaw, FindsTheFacesOfANoisyBoxAndNoneOfACylinder) {
  const double yaw = 17.0 * kDeg;
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 4.0 * kDeg);
  std::vector<Eigen::Vector3f> normals;
  // Two faces seen (600 and 250 normals), the top (not horizontal, ignored), noise of 4 degrees.
  for (int i = 0; i < 850; ++i) {
    const double a = yaw + (i < 600 ? 0.0 : 0.5 * kPi) + noise(rng);
    normals.emplace_back(std::cos(a), std::sin(a), 0.1 * noise(rng));
  }
  for (int i = 0; i < 400; ++i) normals.emplace_back(0.0f, 0.0f, 1.0f);
  const NormalYaw box = dominant_normal_yaw(normals);
  EXPECT_EQ(box.normals, 850);
  EXPECT_LT(quarter_turn_diff(box.yaw_rad, yaw), kFaceYawTolRad);
  EXPECT_GE(box.yaw_rad, 0.0);
  EXPECT_LT(box.yaw_rad, 0.5 * kPi);
  EXPECT_GT(box.support, 0.5);
  // A cylinder's normals point everywhere: the share in a +-3 degree window stays near 6/90.
  std::vector<Eigen::Vector3f> cylinder;
  for (int i = 0; i < 2000; ++i) {
    const double a = 2.0 * kPi * i / 2000;
    cylinder.emplace_back(std::cos(a), std::sin(a), 0.0f);
  }
  EXPECT_LT(dominant_normal_yaw(cylinder).support, 0.1);
  // Zero normals (undefined gradients) are not counted.
  EXPECT_EQ(dominant_normal_yaw({Eigen::Vector3f::Zero()}).normals, 0);
}

TEST(ObjectSdf, TakesTheYawOfTheFacesFromAPartialView) {
  // A yawed box seen from one side only (a 70 degree arc of four views): the yaw of the fit is
  // the faces' (normals of the fused SDF), exact to a fraction of a degree.
  GravityBox truth;
  truth.center = {2.0, 0.0, 0.25};
  truth.extent = {0.8, 0.4, 0.5};
  truth.yaw_rad = 23.0 * kDeg;
  const PinholeCamera K{262.5, 262.5, 160, 120, 320, 240};
  ObjectSdf sdf(truth, 0.02, 0.06, 0.4);
  DepthImage depth;
  std::vector<std::uint8_t> mask;
  for (int k = 0; k < 4; ++k) {
    const double a = kPi + (k - 1.5) * 23.0 * kDeg;
    const Eigen::Vector3d eye = truth.center + Eigen::Vector3d(1.6 * std::cos(a), 1.6 * std::sin(a), 0.8);
    const Eigen::Isometry3d T = look_at(eye, truth.center);
    render(truth, K, T, &depth, &mask);
    sdf.integrate(depth, mask, K, T);
    sdf.integrate(depth, mask, K, T);
  }
  GravityBox faces_box, footprint_box;
  Ellipsoid ell;
  bool from_faces = false;
  const NormalYaw faces = sdf.fit(&faces_box, &ell, 0.02, 0.3, &from_faces);
  EXPECT_TRUE(from_faces);
  EXPECT_EQ(sdf.surface_normals().size(), sdf.surface_points().size());
  sdf.fit(&footprint_box, &ell, 0.02, 2.0, &from_faces);  // support above 1: always the footprint
  EXPECT_FALSE(from_faces);
  test::record("summary", "partial view: faces yaw error %.2f deg (support %.2f of %d normals), footprint yaw error %.2f deg\n",
              quarter_turn_diff(faces_box.yaw_rad, truth.yaw_rad) / kDeg, faces.support, faces.normals,
              quarter_turn_diff(footprint_box.yaw_rad, truth.yaw_rad) / kDeg);
  EXPECT_LT(quarter_turn_diff(faces_box.yaw_rad, truth.yaw_rad), kFaceYawTolRad);
  EXPECT_NEAR(faces_box.extent.z(), truth.extent.z(), kExtentTolM);
}

TEST(DominantNormalYaw, TheModeIsNotDraggedOffTheFaceByALopsidedScatter) {
  const double yaw = 10.0 * kDeg;
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.2 * kDeg);
  std::uniform_real_distribution<double> side(0.5 * kDeg, 2.9 * kDeg);
  std::vector<Eigen::Vector3f> normals;
  for (int i = 0; i < 300; ++i) {  // the face
    const double a = yaw + noise(rng);
    normals.emplace_back(std::cos(a), std::sin(a), 0.0f);
  }
  for (int i = 0; i < 150; ++i) {  // small parts and edges on one side of it, inside the window
    const double a = yaw + side(rng);
    normals.emplace_back(std::cos(a), std::sin(a), 0.0f);
  }
  const NormalYaw mode = dominant_normal_yaw(normals);
  const NormalYaw mean = dominant_normal_yaw(normals, 0.5236, 0.0524, 0.0);
  test::record("summary", "mode %.2f deg off, window mean %.2f deg off\n", quarter_turn_diff(mode.yaw_rad, yaw) / kDeg,
              quarter_turn_diff(mean.yaw_rad, yaw) / kDeg);
  EXPECT_LT(quarter_turn_diff(mode.yaw_rad, yaw), kModeTolRad);
  EXPECT_GT(quarter_turn_diff(mean.yaw_rad, yaw), kMeanDraggedRad);
  EXPECT_DOUBLE_EQ(mode.support, mean.support);  // the support is the window's either way
}

// RMS error of the fused distance of the voxels next to a face (x = face_x, seen along +x) whose
// centres lie within the face's central patch.
double face_rms_error(const ObjectSdf& sdf, double face_x, const GravityBox& box) {
  double sum = 0.0;
  int n = 0;
  const double v = sdf.voxel_m();
  for (double y = box.center.y() - 0.2; y <= box.center.y() + 0.2; y += v)
    for (double z = box.center.z() - 0.15; z <= box.center.z() + 0.15; z += v)
      for (double x = face_x - 1.5 * v; x <= face_x + 1.5 * v; x += v) {
        // The centre of the voxel containing (x, y, z): its true axial distance to the face.
        const Eigen::Vector3d p(x, y, z);
        const double d = sdf.sdf(p);
        if (!(std::abs(d) < 0.03)) continue;  // unobserved or truncated
        const double cx = face_x + v * (std::floor((x - face_x) / v) + 0.5);
        sum += std::pow(d - (face_x - cx), 2);
        ++n;
      }
  return n > 0 ? std::sqrt(sum / n) : 1e9;
}

TEST(ObjectSdf, FarNoisyViewsDoNotWashOutANearOne) {
  GravityBox truth;
  truth.center = {2.0, 0.0, 0.25};
  truth.extent = {0.6, 0.6, 0.5};
  const double face_x = 1.7;
  const PinholeCamera K{262.5, 262.5, 160, 120, 320, 240};
  const Eigen::Vector3d face_centre(face_x, 0.0, 0.25);
  const Eigen::Isometry3d near = look_at(face_centre - Eigen::Vector3d(1.0, 0, 0), face_centre);
  const Eigen::Isometry3d far = look_at(face_centre - Eigen::Vector3d(5.0, 0, 0), face_centre);
  constexpr double kKinect = 1.4e-3;  // sigma = 1.4e-3 z^2
  double rms[2];
  for (int weighted = 0; weighted < 2; ++weighted) {
    // The face's voxel lattice: centres 1 cm either side of it.
    ObjectSdf sdf(truth, 0.02, 0.06, 0.4);
    const double noise_model = weighted ? kKinect : 0.0;
    DepthImage depth;
    std::vector<std::uint8_t> mask;
    render(truth, K, near, &depth, &mask);
    sdf.integrate(depth, mask, K, near, noise_model);
    std::mt19937 rng(11);
    for (int k = 0; k < 10; ++k) {
      render(truth, K, far, &depth, &mask);
      for (float& d : depth.depth_m)
        if (d > 0) d += static_cast<float>(std::normal_distribution<double>(0.0, kKinect * d * d)(rng));
      sdf.integrate(depth, mask, K, far, noise_model);
    }
    rms[weighted] = face_rms_error(sdf, face_x, truth);
  }
  test::record("summary", "face RMS error: %.1f mm fused by inverse variance, %.1f mm with equal weights\n", 1e3 * rms[1],
              1e3 * rms[0]);
  EXPECT_LT(rms[1], kFusedFaceRmsM);
  EXPECT_GT(rms[0], kEqualWeightsRmsM);
}

}  // namespace
}  // namespace opo
