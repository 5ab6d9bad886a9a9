#include "opo/core/box.h"

#include <gtest/gtest.h>

#include <random>

namespace opo {
namespace {

TEST(GravityBox, SignedDistanceAgainstBruteForce) {
  GravityBox b;
  b.center = {1, 2, 0.5};
  b.yaw_rad = 0.7;
  b.extent = {2.0, 1.0, 1.0};
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-3, 3);
  // Reference: distance to densely sampled surface points (sign from the local box test).
  std::vector<Eigen::Vector3d> surface;
  const Eigen::Matrix3d R = b.rotation();
  for (int face = 0; face < 6; ++face)
    for (int i = 0; i <= 40; ++i)
      for (int j = 0; j <= 40; ++j) {
        Eigen::Vector3d s;
        const int ax = face / 2;
        s[ax] = face % 2 ? 0.5 : -0.5;
        s[(ax + 1) % 3] = -0.5 + i / 40.0;
        s[(ax + 2) % 3] = -0.5 + j / 40.0;
        surface.push_back(b.center + R * s.cwiseProduct(b.extent));
      }
  for (int t = 0; t < 200; ++t) {
    const Eigen::Vector3d p = b.center + Eigen::Vector3d(u(rng), u(rng), u(rng));
    double best = 1e9;
    for (const auto& s : surface) best = std::min(best, (s - p).norm());
    const Eigen::Vector3d local = R.transpose() * (p - b.center);
    const bool inside = (local.cwiseAbs() - 0.5 * b.extent).maxCoeff() < 0;
    Eigen::Vector3d g;
    const double d = b.signed_distance(p, &g);
    EXPECT_NEAR(d, inside ? -best : best, 0.04) << p.transpose();
    EXPECT_NEAR(g.norm(), 1.0, 1e-9);
  }
}

TEST(GravityBox, CircumscribedEllipsoidContainsCorners) {
  GravityBox b;
  b.extent = {2.0, 1.0, 0.5};
  const Ellipsoid e = b.circumscribed_ellipsoid();
  for (const auto& c : b.corners()) EXPECT_NEAR(e.mahalanobis_sq(c), 1.0, 1e-9);
  b.extent.y() = 0.0;
  EXPECT_FALSE(b.validate().is_ok());
}

}  // namespace
}  // namespace opo
