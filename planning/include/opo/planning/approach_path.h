// The approach phase's path search: A* over a 2-D grid of the chassis' clearance, from the
// robot's position to the observation loop's entry. A cell is free when the chassis disc there
// (footprint radius + safety) clears the occupancy map's distance field at every height the
// robot's body occupies, and the target's box by the footprint + object safety. Blocked cells are
// not forbidden but cost kBlockedCostFactor per metre, so a start or an entry inside an inflated
// obstacle still gets a path (the shortest way out) and the result says it crossed blocked cells.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "opo/core/box.h"
#include "opo/planning/distance_field.h"

namespace opo {

struct ApproachGridConfig {
  double resolution_m = 0.1;
  double chassis_clearance_m = 0.4;  // footprint radius + obstacle safety
  double object_clearance_m = 0.4;   // footprint radius + object safety, to the target's box
  // Heights (m) at which the chassis disc must clear the map: the chassis and the folded arm.
  std::vector<double> body_heights_m = {0.15, 0.45, 0.8, 1.15};
  // Cells closer to an obstacle than this extra margin cost more (up to 2x), so the path keeps
  // off walls where it can.
  double comfort_margin_m = 0.3;
  double padding_m = 3.0;  // grid margin around the start and the goal
};

struct ApproachPath {
  std::vector<Eigen::Vector2d> points;  // start ... goal, shortcut to line-of-sight corners
  double length_m = 0.0;
  double cost = 0.0;             // the searched grid path's cost (before the shortcut)
  bool crosses_blocked = false;  // some cell on the way is not free (e.g. the start itself)
  int expanded = 0;              // A* nodes expanded
};

constexpr double kBlockedCostFactor = 50.0;

// Clearance test of one position: true when the chassis disc clears the map and the target.
bool approach_cell_free(const Eigen::Vector2d& p, const GravityBox& target, const DistanceField* map,
                        const ApproachGridConfig& cfg);

// A* (8-connected, Euclidean heuristic: admissible since every step costs at least its length).
ApproachPath plan_approach_path(const Eigen::Vector2d& start, const Eigen::Vector2d& goal,
                                const GravityBox& target, const DistanceField* map,
                                const ApproachGridConfig& cfg);

// Reference for tests: Dijkstra over the same grid and costs, no heuristic, no shortcut;
// returns the optimal path cost.
double approach_path_reference_cost(const Eigen::Vector2d& start, const Eigen::Vector2d& goal,
                                    const GravityBox& target, const DistanceField* map,
                                    const ApproachGridConfig& cfg);

}  // namespace opo
