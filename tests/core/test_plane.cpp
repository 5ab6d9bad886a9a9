#include "opo/core/plane.h"

#include <gtest/gtest.h>

#include <random>

#include "opo/core/geometry.h"

namespace opo {
namespace {

constexpr double kTol = 1e-9;

TEST(Plane, FromImageLinePassesThroughOpticalCentreAndBackProjectsTheLine) {
  const PinholeCamera cam;
  const Plane bottom = bottom_fov_plane(cam, 390.0);
  EXPECT_NEAR(bottom.offset, 0.0, kTol);
  // Points on row 390 at any depth lie on the plane; rows above are inside (positive).
  for (double u : {0.0, 320.0, 640.0}) {
    for (double z : {0.5, 3.0}) {
      EXPECT_NEAR(bottom.signed_distance(cam.backproject({u, 390.0}, z)), 0.0, kTol);
      EXPECT_GT(bottom.signed_distance(cam.backproject({u, 200.0}, z)), 0.0);
      EXPECT_LT(bottom.signed_distance(cam.backproject({u, 450.0}, z)), 0.0);
    }
  }
}

TEST(Plane, FrustumPlanesArePositiveExactlyInsideTheBox) {
  const PinholeCamera cam;
  const ImageBox box = fov_box(cam, 120, 90);
  const auto planes = frustum_planes(cam, box);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-100, 740), v(-100, 580), z(0.3, 8.0);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector2d px(u(rng), v(rng));
    const Eigen::Vector3d p = cam.backproject(px, z(rng));
    bool inside_planes = true;
    for (const auto& pl : planes) inside_planes = inside_planes && pl.signed_distance(p) > 0.0;
    const bool inside_box =
        px.x() > box.x_min && px.x() < box.x_max && px.y() > box.y_min && px.y() < box.y_max;
    EXPECT_EQ(inside_planes, inside_box) << px.transpose();
  }
}

TEST(Plane, TransformKeepsSignedDistances) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-2, 2);
  const Plane pa = Plane::from_coefficients({0.3, -0.5, 0.8, 0.4});
  for (int i = 0; i < 50; ++i) {
    const Eigen::Isometry3d T_b_a =
        make_pose(Eigen::Vector3d(u(rng), u(rng), u(rng)), rotation_from_rpy(u(rng), u(rng), u(rng)));
    const Plane pb = transform_plane(T_b_a, pa);
    const Eigen::Vector3d x_a(u(rng), u(rng), u(rng));
    EXPECT_NEAR(pb.signed_distance(T_b_a * x_a), pa.signed_distance(x_a), kTol);
    EXPECT_NEAR(pb.normal.norm(), 1.0, kTol);
  }
}

TEST(Plane, ZeroNormalThrows) {
  EXPECT_THROW(Plane::from_coefficients({0, 0, 0, 1}), std::invalid_argument);
}

}  // namespace
}  // namespace opo
