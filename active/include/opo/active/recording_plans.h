// Observation plans for a mapped recording (`opo run`, docs/run.md): each object cluster of the
// map scored by how much of it the map has observed, and a plan for every cluster not yet
// observed well, in the active loop's order (nearest first, each plan starting where the previous
// one ends), against the recording's own OctoMap.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "opo/active/active_mapper.h"
#include "opo/core/config.h"
#include "opo/mapping/object_map.h"
#include "opo/mapping/occupancy_map.h"
#include "opo/perception/floor.h"
#include "opo/planning/planner.h"

namespace opo {

struct RunConfig {
  FloorConfig floor;
  int floor_frames = 40;       // frames sampled for the floor estimate, spread over the recording
  int floor_pixel_stride = 8;  // every n-th pixel and row of them
  // A cluster whose observed share reaches this gets no plan.
  double well_observed_share = 0.9;
  int surface_samples = 400;  // over the cluster's ellipsoid
  int max_plans = 10;
  Status validate() const;
};
void read_config(const yaml::Reader& r, RunConfig* c);
void write_config(ConfigWriter& w, const RunConfig& c);

// How much of a cluster the map has observed. Points spread evenly over the cluster box's
// inscribed ellipsoid (its underside, whose outward normal points more than 60° down, left out:
// it rests on the floor or is hidden under the object); a point is observed where the map holds
// known free space just outside the surface along its outward normal, before the box's boundary
// plus two voxels: some view saw that side and carved the space in front of it.
struct ClusterCoverage {
  int samples = 0, observed = 0;
  double share() const { return samples > 0 ? static_cast<double>(observed) / samples : 0.0; }
};
ClusterCoverage cluster_coverage(const OccupancyMap& map, double resolution_m, const GravityBox& box, int samples);

// The planner's obstacles: the map's occupied voxels above the floor's speckle
// (ActiveConfig::obstacle_min_height_m, PlannerConfig::floor_clearance_m), as a distance field over
// the workspace grown by ActiveConfig::workspace_margin_m. Null when nothing is occupied.
std::shared_ptr<const DistanceField> obstacle_field(const OccupancyMap& map, const ActiveConfig& active,
                                                    const PlannerConfig& planner, const Workspace& workspace);

// The cluster holds an object seen at least min_observations times (a target, not noise).
bool cluster_confirmed(const ObjectMap& objects, const ObjectCluster& cluster, int min_observations);

// The chassis pose under a camera pose: the camera's x, y, facing the way it looks.
Eigen::Vector3d chassis_under_camera(const Eigen::Isometry3d& T_world_camera);

struct ClusterPlan {
  ObjectCluster cluster;
  ClusterCoverage coverage;
  // "planned", "well observed" (no plan needed), "unconfirmed" (no object seen often enough),
  // "over max_plans", or the planner's error.
  std::string status;
  int order = -1;  // position in the planning order; -1: not planned
  std::optional<Plan> plan;
  ObservationTarget target;
  std::shared_ptr<const DistanceField> map;  // what it was planned against
};

// Plans for every cluster of `objects` that is confirmed and not well observed, nearest first
// from `start` (chassis x, y, yaw); each next plan starts at the previous plan's last state.
// Every cluster is in the result, in the map's cluster order. progress gets one line per plan.
Result<std::vector<ClusterPlan>> plan_recording(std::shared_ptr<const Kinematics> kin, const OccupancyMap& map,
                                                double resolution_m, const ObjectMap& objects,
                                                const Eigen::Vector3d& start, const RunConfig& run,
                                                const ActiveConfig& active, const PlannerConfig& planner,
                                                const std::function<void(const std::string&)>& progress = nullptr);

}  // namespace opo
