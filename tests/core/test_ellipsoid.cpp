#include "opo/core/ellipsoid.h"

#include <gtest/gtest.h>

#include <random>

#include "opo/core/geometry.h"
#include "support/test_camera.h"

namespace opo {
namespace {
using test::look_at;

// Sampling the surface on a 400 x 200 grid approaches the exact box to well under a pixel.
constexpr double kBruteForceTolPx = 0.5;
constexpr double kExactTolPx = 1e-3;

ImageBox brute_force_box(const Ellipsoid& e, const PinholeCamera& cam,
                         const Eigen::Isometry3d& T_world_camera) {
  const Eigen::Isometry3d T_cw = T_world_camera.inverse();
  ImageBox b{1e18, 1e18, -1e18, -1e18};
  for (int i = 0; i < 400; ++i) {
    for (int j = 0; j <= 200; ++j) {
      const double az = 2.0 * kPi * i / 400.0, el = -kPi / 2 + kPi * j / 200.0;
      const auto uv = cam.project(T_cw * e.surface_point(az, el));
      EXPECT_TRUE(uv.has_value());
      if (!uv) continue;
      b.x_min = std::min(b.x_min, uv->x());
      b.y_min = std::min(b.y_min, uv->y());
      b.x_max = std::max(b.x_max, uv->x());
      b.y_max = std::max(b.y_max, uv->y());
    }
  }
  return b;
}

TEST(Ellipsoid, ReferenceUnitSphere) {
  const PinholeCamera cam{525, 525, 320, 240, 640, 480};
  Ellipsoid e;  // unit sphere at the origin
  const Eigen::Isometry3d T_wc = make_pose(Eigen::Vector3d(0, 0, -5), Eigen::Matrix3d::Identity());
  const ProjectedBox pb = project_ellipsoid(e, cam, T_wc);
  ASSERT_TRUE(pb.ok());
  EXPECT_NEAR(pb.box.x_min, 212.835, kExactTolPx);
  EXPECT_NEAR(pb.box.y_min, 132.835, kExactTolPx);
  EXPECT_NEAR(pb.box.x_max, 427.165, kExactTolPx);
  EXPECT_NEAR(pb.box.y_max, 347.165, kExactTolPx);
}

TEST(Ellipsoid, BoxMatchesBruteForceProjectionForRandomPoses) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-1, 1), r(0.1, 2.5), ang(-kPi, kPi), d(2.0, 12.0);
  const PinholeCamera cam;
  int checked = 0;
  for (int trial = 0; trial < 200; ++trial) {
    Ellipsoid e;
    e.center = Eigen::Vector3d(3 * u(rng), 3 * u(rng), 2 * u(rng));
    e.rotation = rotation_from_rpy(ang(rng), ang(rng), ang(rng));
    e.radii = Eigen::Vector3d(r(rng), r(rng), r(rng));
    const Eigen::Vector3d dir = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    const Eigen::Vector3d eye = e.center + (e.radii.maxCoeff() + d(rng)) * dir;
    // Aim near the object, not exactly at it, so boxes land anywhere (also off-image).
    const Eigen::Vector3d target = e.center + 0.8 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Isometry3d T_wc = look_at(eye, target);
    const ProjectedBox pb = project_ellipsoid(e, cam, T_wc);
    if (!pb.ok()) continue;  // crossing the principal plane: covered by its own test
    const ImageBox bf = brute_force_box(e, cam, T_wc);
    // Sampled points lie inside the exact box and come within the sampling tolerance of it.
    const double scale = std::max(1.0, std::max(pb.box.width(), pb.box.height()) / 400.0);
    EXPECT_GE(bf.x_min, pb.box.x_min - 1e-6);
    EXPECT_GE(bf.y_min, pb.box.y_min - 1e-6);
    EXPECT_LE(bf.x_max, pb.box.x_max + 1e-6);
    EXPECT_LE(bf.y_max, pb.box.y_max + 1e-6);
    EXPECT_NEAR(bf.x_min, pb.box.x_min, kBruteForceTolPx * scale);
    EXPECT_NEAR(bf.y_min, pb.box.y_min, kBruteForceTolPx * scale);
    EXPECT_NEAR(bf.x_max, pb.box.x_max, kBruteForceTolPx * scale);
    EXPECT_NEAR(bf.y_max, pb.box.y_max, kBruteForceTolPx * scale);
    ++checked;
  }
  EXPECT_GT(checked, 150);
}

TEST(Ellipsoid, FailureStates) {
  const PinholeCamera cam;
  Ellipsoid e;
  e.radii = {1.0, 0.5, 0.8};
  // Camera inside the ellipsoid.
  EXPECT_EQ(project_ellipsoid(e, cam, look_at({0.1, 0.0, 0.1}, {1, 0, 0})).status,
            ProjectionStatus::kInside);
  // Centre behind the camera (camera outside, looking away).
  EXPECT_EQ(project_ellipsoid(e, cam, look_at({3, 0, 0}, {6, 0, 0})).status,
            ProjectionStatus::kBehind);
  // Centre in front but the ellipsoid crosses the principal plane: looking sideways past it.
  EXPECT_EQ(project_ellipsoid(e, cam, look_at({1.2, -0.2, 0}, {1.2, 5, 0})).status,
            ProjectionStatus::kNotEllipse);
  // Same ellipsoid seen properly.
  EXPECT_TRUE(project_ellipsoid(e, cam, look_at({4, 0, 0}, {0, 0, 0})).ok());
}

TEST(Ellipsoid, ConicBoxRejectsNonEllipseConics) {
  Eigen::Matrix3d C = Eigen::Matrix3d::Identity();  // C*33 > 0
  EXPECT_EQ(conic_bounding_box(C).status, ProjectionStatus::kNotEllipse);
}

TEST(Ellipsoid, DualQuadricRoundTrip) {
  Ellipsoid e;
  e.center = {1, -2, 0.5};
  e.rotation = rotation_from_rpy(0.3, -0.2, 1.1);
  e.radii = {0.5, 1.5, 0.9};
  auto back = Ellipsoid::from_dual_quadric(-3.0 * e.dual_quadric());  // any scale
  ASSERT_TRUE(back.is_ok());
  EXPECT_LT((back->center - e.center).norm(), 1e-9);
  EXPECT_LT((back->dual_quadric() - e.dual_quadric()).norm(), 1e-9);
  // Point quadric: negative inside, zero on the surface.
  const Eigen::Matrix4d Q = e.point_quadric();
  const Eigen::Vector3d s = e.surface_point(0.7, 0.3);
  EXPECT_NEAR(s.homogeneous().dot(Q * s.homogeneous()), 0.0, 1e-9);
  EXPECT_LT(e.center.homogeneous().dot(Q * e.center.homogeneous()), 0.0);
  EXPECT_NEAR(e.mahalanobis_sq(s), 1.0, 1e-9);
}

TEST(Ellipsoid, ValidateRejectsZeroRadius) {
  Ellipsoid e;
  e.radii = {1.0, 0.0, 1.0};
  EXPECT_FALSE(e.validate().is_ok());
  EXPECT_FALSE(Ellipsoid::from_dual_quadric(Eigen::Matrix4d::Zero()).is_ok());
}

}  // namespace
}  // namespace opo
