// The approach's path search: optimal on its grid (against Dijkstra), clear of a wall and of the
// target, straight where nothing is in the way, and a way out from a start inside an obstacle.
#include "opo/planning/approach_path.h"

#include <gtest/gtest.h>

#include <random>

#include "planning_test_util.h"

namespace opo {
namespace {

// A wall segment of occupied points: along y from y0 to y1 at x, 0.1 .. 1.5 m high.
std::vector<Eigen::Vector3d> wall(double x, double y0, double y1) {
  std::vector<Eigen::Vector3d> pts;
  for (double y = y0; y <= y1; y += 0.05)
    for (double z = 0.1; z <= 1.5; z += 0.05) pts.emplace_back(x, y, z);
  return pts;
}

// Every point of the polyline, sampled at 2 cm, clears the map and the target by the
// clearances less half a cell's diagonal: the search tests cell centres.
bool path_is_free(const ApproachPath& p, const GravityBox& target, const DistanceField* map, ApproachGridConfig cfg) {
  const double half_diagonal = 0.5 * std::sqrt(2.0) * cfg.resolution_m;
  cfg.chassis_clearance_m -= half_diagonal;
  cfg.object_clearance_m -= half_diagonal;
  for (std::size_t i = 1; i < p.points.size(); ++i) {
    const Eigen::Vector2d a = p.points[i - 1], b = p.points[i];
    const int n = std::max(1, static_cast<int>((b - a).norm() / 0.02));
    for (int k = 0; k <= n; ++k)
      if (!approach_cell_free(a + (b - a) * (double(k) / n), target, map, cfg)) return false;
  }
  return true;
}

TEST(ApproachPath, StraightWhereNothingIsInTheWay) {
  constexpr double kStraightTol = 1e-9;
  const GravityBox target = test::make_box(10, 0, 1, 1, 1);
  const ApproachGridConfig cfg;
  const ApproachPath p = plan_approach_path({0, 0}, {6, 1}, target, nullptr, cfg);
  ASSERT_EQ(p.points.size(), 2u);  // the shortcut leaves the straight segment
  EXPECT_NEAR(p.length_m, std::hypot(6.0, 1.0), kStraightTol);
  EXPECT_FALSE(p.crosses_blocked);
}

TEST(ApproachPath, AroundAWallAndTheTargetOptimalOnItsGrid) {
  // A 4 m wall between start and goal, and the target's box on the straight line behind it.
  const DistanceField map(wall(2.0, -2.0, 2.0), {-2, -5, -0.2}, {8, 5, 2.0}, 0.05);
  const GravityBox target = test::make_box(4.5, 0, 1.2, 1.2, 1);
  ApproachGridConfig cfg;
  cfg.comfort_margin_m = 0.0;  // pure length: the optimum is the taut string around the wall's end
  const Eigen::Vector2d start(0, 0), goal(7, 0);
  const ApproachPath p = plan_approach_path(start, goal, target, &map, cfg);
  EXPECT_FALSE(p.crosses_blocked);
  EXPECT_TRUE(path_is_free(p, target, &map, cfg));
  // A* with an admissible heuristic finds Dijkstra's optimum on the same grid.
  constexpr double kCostTol = 1e-9;
  EXPECT_NEAR(p.cost, approach_path_reference_cost(start, goal, target, &map, cfg), kCostTol);
  // It passes the wall's end (|y| >= 2 m at x = 2 m): no path is shorter than that, and the
  // shortcut path is no longer than the grid's.
  const double lower_bound = std::hypot(2.0, 2.0) + std::hypot(5.0, 2.0);
  EXPECT_GT(p.length_m, lower_bound);
  EXPECT_LE(p.length_m, p.cost + 1e-9);
}

TEST(ApproachPath, RandomWallsMatchTheReference) {
  constexpr double kCostTol = 1e-9;
  std::mt19937 rng(29);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  ApproachGridConfig cfg;
  for (int t = 0; t < 20; ++t) {
    std::vector<Eigen::Vector3d> pts;
    for (int w = 0; w < 3; ++w) {
      const auto seg = wall(1 + 4 * u(rng), -3 + 3 * u(rng), 3 * u(rng));
      pts.insert(pts.end(), seg.begin(), seg.end());
    }
    const DistanceField map(pts, {-4, -7, -0.2}, {10, 7, 2.0}, 0.1);
    const GravityBox target = test::make_box(8, 4 * u(rng) - 2, 1, 1, 1, u(rng));
    const Eigen::Vector2d start(-0.5, 4 * u(rng) - 2), goal(6.5, 4 * u(rng) - 2);
    const ApproachPath p = plan_approach_path(start, goal, target, &map, cfg);
    EXPECT_NEAR(p.cost, approach_path_reference_cost(start, goal, target, &map, cfg), kCostTol) << t;
    if (!p.crosses_blocked) {
      EXPECT_TRUE(path_is_free(p, target, &map, cfg)) << t;
    }
    EXPECT_GE(p.length_m, (goal - start).norm() - 1e-9);
  }
}

TEST(ApproachPath, AStartInsideAnObstacleGetsTheWayOut) {
  const DistanceField map(wall(0.2, -1.0, 1.0), {-3, -3, -0.2}, {6, 3, 2.0}, 0.05);
  const GravityBox target = test::make_box(10, 0, 1, 1, 1);
  const ApproachGridConfig cfg;
  ASSERT_FALSE(approach_cell_free({0, 0}, target, &map, cfg));
  const ApproachPath p = plan_approach_path({0, 0}, {-2.5, 0}, target, &map, cfg);
  EXPECT_TRUE(p.crosses_blocked);
  ASSERT_GE(p.points.size(), 2u);
  EXPECT_EQ(p.points.back(), Eigen::Vector2d(-2.5, 0));
  EXPECT_LT(p.length_m, 3.0);  // straight away from the wall, not around it
}

}  // namespace
}  // namespace opo
