#include "opo/eval/box_metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "opo/core/geometry.h"

namespace opo {
namespace {

constexpr double kTol = 1e-9;

GravityBox cube(double x, double y, double z, double side = 1.0, double yaw = 0.0) {
  GravityBox b;
  b.center = {x, y, z};
  b.extent = Eigen::Vector3d::Constant(side);
  b.yaw_rad = yaw;
  return b;
}

TEST(Iou3d, AnalyticCases) {
  EXPECT_NEAR(iou_3d(cube(0, 0, 0), cube(0, 0, 0)), 1.0, kTol);               // identical
  EXPECT_NEAR(iou_3d(cube(0, 0, 0), cube(5, 0, 0)), 0.0, kTol);               // disjoint
  EXPECT_NEAR(iou_3d(cube(0, 0, 0), cube(1, 0, 0)), 0.0, kTol);               // touching faces
  EXPECT_NEAR(iou_3d(cube(0, 0, 0), cube(0, 0, 1)), 0.0, kTol);               // touching vertically
  EXPECT_NEAR(iou_3d(cube(0, 0, 0, 2.0), cube(0.2, 0.1, 0, 1.0)), 1.0 / 8.0, kTol);  // contained
  EXPECT_NEAR(iou_3d(cube(0, 0, 0), cube(0.5, 0, 0)), 1.0 / 3.0, kTol);       // half a side
  // A 45-degree yawed unit cube against an axis-aligned one: the footprints meet in a regular
  // octagon of area 2(sqrt(2) - 1).
  const double oct = 2.0 * (std::sqrt(2.0) - 1.0);
  EXPECT_NEAR(iou_3d(cube(0, 0, 0, 1.0, kPi / 4), cube(0, 0, 0)), oct / (2.0 - oct), kTol);
}

TEST(Iou3d, MatchesMonteCarloForRandomBoxes) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1), e(0.3, 2.0), yaw(-kPi, kPi);
  for (int t = 0; t < 20; ++t) {
    GravityBox a, b;
    a.center = {0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng)};
    b.center = {0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng)};
    a.extent = {e(rng), e(rng), e(rng)};
    b.extent = {e(rng), e(rng), e(rng)};
    a.yaw_rad = yaw(rng);
    b.yaw_rad = yaw(rng);
    // Monte Carlo over a's volume: fraction inside b gives the intersection.
    std::uniform_real_distribution<double> h(-0.5, 0.5);
    int inside = 0;
    constexpr int kN = 200000;
    for (int k = 0; k < kN; ++k) {
      const Eigen::Vector3d p = a.center + a.rotation() * Eigen::Vector3d(h(rng), h(rng), h(rng)).cwiseProduct(a.extent);
      inside += b.signed_distance(p) < 0;
    }
    const double inter = a.extent.prod() * inside / kN;
    const double mc = inter / (a.extent.prod() + b.extent.prod() - inter);
    EXPECT_NEAR(iou_3d(a, b), mc, 0.01) << "trial " << t;
  }
}

TEST(BoxErrors, SizeIouTranslationRotation) {
  GravityBox t = cube(1, 2, 0.5);
  t.extent = {2, 1, 1};
  GravityBox e = t;
  e.center += Eigen::Vector3d(0.3, 0.4, 0);
  e.yaw_rad = kPi + 0.1;  // a box turned by pi is the same box
  EXPECT_NEAR(size_iou(e, t), 1.0, kTol);
  EXPECT_NEAR(translation_error_m(e, t), 0.5, kTol);
  EXPECT_NEAR(rotation_error_rad(e, t), 0.1, 1e-9);
  e.extent = {1, 1, 1};
  EXPECT_NEAR(size_iou(e, t), 0.5, kTol);
  GravityBox sq = cube(0, 0, 0);
  GravityBox sq2 = sq;
  sq2.yaw_rad = kPi / 2 + 0.05;  // a square footprint repeats every 90 degrees
  EXPECT_NEAR(rotation_error_rad(sq2, sq), 0.05, 1e-9);
}

TEST(BoxErrors, QuarterTurnWithSwappedExtentsIsTheSameBox) {
  GravityBox t = cube(0, 0, 0.5);
  t.extent = {0.73, 0.47, 0.68};
  GravityBox e = t;
  e.yaw_rad = kPi / 2 + 0.02;  // the same footprint described the other way round
  e.extent = {0.47, 0.73, 0.68};
  EXPECT_NEAR(rotation_error_rad(e, t), 0.02, 1e-9);
  EXPECT_NEAR(size_iou(e, t), 1.0, kTol);
  EXPECT_NEAR(iou_3d(e, t), iou_3d(equivalent_box_nearest(e, t), t), kTol);
  // A genuinely turned box keeps its error: same extents, 90 degrees off.
  GravityBox turned = t;
  turned.yaw_rad = kPi / 2;
  EXPECT_NEAR(rotation_error_rad(turned, t), 0.0, 1e-9);  // described as (0.47, 0.73) at yaw 0 ...
  EXPECT_LT(size_iou(turned, t), 0.7);                     // ... whose size does not match
}

}  // namespace
}  // namespace opo
