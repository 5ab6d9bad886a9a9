#include "opo/core/geometry.h"

#include <gtest/gtest.h>

#include <random>

namespace opo {
namespace {

constexpr double kTol = 1e-12;

TEST(Geometry, WrapAngle) {
  EXPECT_NEAR(wrap_angle(0.0), 0.0, kTol);
  EXPECT_NEAR(wrap_angle(3.0 * kPi), kPi, 1e-9);
  EXPECT_NEAR(wrap_angle(-kPi), kPi, 1e-9);  // (-pi, pi]
  EXPECT_NEAR(wrap_angle(2.0 * kPi + 0.5), 0.5, 1e-9);
  EXPECT_NEAR(wrap_angle(-2.0 * kPi - 0.5), -0.5, 1e-9);
}

TEST(Geometry, RpyRoundTrip) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0), up(-1.5, 1.5);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d rpy(u(rng), up(rng), u(rng));
    const Eigen::Matrix3d R = rotation_from_rpy(rpy[0], rpy[1], rpy[2]);
    EXPECT_TRUE(is_rotation(R));
    const Eigen::Vector3d back = rpy_from_rotation(R);
    EXPECT_LT((rotation_from_rpy(back[0], back[1], back[2]) - R).norm(), 1e-9);
  }
}

TEST(Geometry, YawOnlyRpyIsRotationAboutZ) {
  const Eigen::Matrix3d R = rotation_from_rpy(0.0, 0.0, kPi / 2);
  EXPECT_LT((R * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), kTol);
}

TEST(Geometry, QuaternionZeroNormIsAnError) {
  auto q = quaternion_from_xyzw(0, 0, 0, 0);
  ASSERT_FALSE(q.is_ok());
  EXPECT_NE(q.status().message().find("zero norm"), std::string::npos);
  EXPECT_FALSE(quaternion_from_xyzw(0, 0, std::nan(""), 1).is_ok());
  auto q2 = quaternion_from_xyzw(0, 0, 0, 2.0);  // normalised
  ASSERT_TRUE(q2.is_ok());
  EXPECT_NEAR(q2->w(), 1.0, kTol);
}

TEST(Geometry, So3ExpLogRoundTrip) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    Eigen::Vector3d w(n(rng), n(rng), n(rng));
    if (w.norm() > 3.0) w *= 3.0 / w.norm();
    const Eigen::Matrix3d R = so3_exp(w);
    EXPECT_TRUE(is_rotation(R, 1e-9));
    EXPECT_LT((so3_log(R) - w).norm(), 1e-9);
  }
}

TEST(Geometry, Se2ToSe3ComposesLikePlanarPoses) {
  const Eigen::Isometry3d A = se2_to_se3(1.0, 2.0, 0.5), B = se2_to_se3(-0.3, 0.7, -1.2);
  const Eigen::Isometry3d AB = A * B;
  const double yaw = 0.5 - 1.2;
  const Eigen::Vector2d t = Eigen::Vector2d(1, 2) + Eigen::Rotation2Dd(0.5) * Eigen::Vector2d(-0.3, 0.7);
  EXPECT_LT((AB.matrix() - se2_to_se3(t.x(), t.y(), yaw).matrix()).norm(), 1e-12);
}

TEST(Geometry, OrthonormalizeFixesSmallErrors) {
  const Eigen::Matrix3d R0 = rotation_from_rpy(0.1, 0.2, 0.3);
  Eigen::Matrix3d R = R0;
  R(0, 1) += 1e-4;
  EXPECT_FALSE(is_rotation(R, 1e-6));
  EXPECT_TRUE(is_rotation(orthonormalize(R), 1e-9));
  EXPECT_NEAR(rotation_angle_between(R0, orthonormalize(R)), 0.0, 1e-3);
}

}  // namespace
}  // namespace opo
