#include "opo/planning/distance_field.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

namespace opo {
namespace {

constexpr double kRes = 0.05;
// Cell quantisation: the exact EDT is to cell centres; interpolation adds up to ~1 cell.
constexpr double kTol = 1.0 * kRes;

TEST(DistanceField, MatchesBruteForceNearestPoint) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  std::vector<Eigen::Vector3d> occ;
  for (int i = 0; i < 60; ++i) occ.emplace_back(u(rng), u(rng), 0.5 * u(rng) + 0.75);
  const DistanceField f(occ, Eigen::Vector3d(-2, -2, 0), Eigen::Vector3d(2, 2, 1.5), kRes);
  EXPECT_EQ(f.occupied_count(), 60u);
  for (int t = 0; t < 300; ++t) {
    const Eigen::Vector3d p(u(rng), u(rng), 0.5 * u(rng) + 0.75);
    double best = 1e9;
    for (const auto& o : occ) best = std::min(best, (o - p).norm());
    EXPECT_NEAR(f.distance(p), std::max(0.0, best - 0.5 * kRes), kTol) << p.transpose();
    EXPECT_NEAR(f.cell_distance(p), std::max(0.0, best - 0.5 * kRes), kTol);
  }
}

TEST(DistanceField, GradientPointsAway) {
  const DistanceField f({Eigen::Vector3d(0, 0, 1)}, Eigen::Vector3d(-1, -1, 0),
                        Eigen::Vector3d(1, 1, 2), kRes);
  Eigen::Vector3d g;
  const double d = f.distance(Eigen::Vector3d(0.5, 0.0, 1.0), &g);
  EXPECT_NEAR(d, 0.5 - 0.5 * kRes, kTol);
  EXPECT_GT(g.x(), 0.8);
  EXPECT_NEAR(g.norm(), 1.0, 0.2);
  EXPECT_GT(f.distance(Eigen::Vector3d(50, 0, 0)), 1e3);  // outside the grid: free
}

TEST(DistanceField, LoadsTheRealOctomap) {
  const std::string path = std::string(OPO_DATASETS_DIR) + "/octomap/geb079.bt";
  double res = 0.0;
  auto pts = load_octomap_occupied(path, -1e9, &res);
  ASSERT_TRUE(pts.is_ok()) << pts.status().message();
  EXPECT_NEAR(res, 0.08, 1e-9);
  EXPECT_GT(pts->size(), 1000u);
  EXPECT_EQ(load_octomap_occupied("/nonexistent.bt", 0, nullptr).status().code(), StatusCode::kNotFound);
  const std::string bad = ::testing::TempDir() + "/bad.bt";
  { std::ofstream(bad) << "not an octree"; }
  EXPECT_EQ(load_octomap_occupied(bad, 0, nullptr).status().code(), StatusCode::kParseError);
}

}  // namespace
}  // namespace opo
