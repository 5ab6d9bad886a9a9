#include "opo/mapping/object_sdf.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "opo/core/geometry.h"
#include "support/test_camera.h"

namespace opo {
namespace {
using test::look_at;

constexpr double kExtentTolM = 0.05;  // 2.5 voxels
// A thin object keeps enough surface voxels to be fitted from its SDF (ObjectMapConfig's
// min_surface_points). Measured: 236; 8 with the centre ray alone as the free-space test.
constexpr std::size_t kMinThinSurfaceVoxels = 200;

// Depth image of an axis-aligned box (and a floor at z = 0) by ray casting; mask = box pixels.
void render(const GravityBox& box, const PinholeCamera& K, const Eigen::Isometry3d& T_wc, DepthImage* depth,
            std::vector<std::uint8_t>* mask) {
  depth->width = K.width;
  depth->height = K.height;
  depth->depth_m.assign(K.width * K.height, 0.0f);
  mask->assign(K.width * K.height, 0);
  const Eigen::Vector3d lo = box.center - 0.5 * box.extent, hi = box.center + 0.5 * box.extent;
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) {
      const Eigen::Vector3d dc = K.backproject({u + 0.5, v + 0.5}, 1.0);
      const Eigen::Vector3d d = T_wc.linear() * dc, o = T_wc.translation();
      double t0 = 0, t1 = 1e9;
      for (int k = 0; k < 3; ++k) {
        const double a = (lo[k] - o[k]) / d[k], b = (hi[k] - o[k]) / d[k];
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

}  // namespace
}  // namespace opo
