#include "opo/mapping/object_sdf.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "opo/core/geometry.h"
#include "support/test_camera.h"

namespace opo {
namespace {
using test::look_at;

constexpr double kExtentTolM = 0.05;  // 2.5 voxels
constexpr double kDeg = kPi / 180.0;
// Yaw of a box's faces from its fused SDF's normals: measured 0.02 degrees off for the partial
// view below, where the smallest footprint of the same points is 0.38 degrees off (and the
// field's gradient, taken as the normal, 4 degrees).
constexpr double kFaceYawTolRad = 0.3 * kDeg;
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
  std::printf("thin box: %zu surface voxels\n", n);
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
  std::printf("partial view: faces yaw error %.2f deg (support %.2f of %d normals), footprint yaw error %.2f deg\n",
              quarter_turn_diff(faces_box.yaw_rad, truth.yaw_rad) / kDeg, faces.support, faces.normals,
              quarter_turn_diff(footprint_box.yaw_rad, truth.yaw_rad) / kDeg);
  EXPECT_LT(quarter_turn_diff(faces_box.yaw_rad, truth.yaw_rad), kFaceYawTolRad);
  EXPECT_NEAR(faces_box.extent.z(), truth.extent.z(), kExtentTolM);
}

}  // namespace
}  // namespace opo
