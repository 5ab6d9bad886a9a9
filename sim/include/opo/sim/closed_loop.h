// The active loop in the simulator: ActiveMapper with ObjectSlam against a SimRobot in a scene,
// and the per-frame truth kept beside what the loop estimated, for evaluation (eval/sim_metrics.h).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "opo/active/active_mapper.h"
#include "opo/active/recording_plans.h"
#include "opo/core/config.h"
#include "opo/planning/planner_config.h"
#include "opo/sim/scene.h"
#include "opo/sim/sim_robot.h"
#include "opo/slam/object_slam.h"

namespace opo {

// The configuration file's sections, shared by `opo sim` and `opo map` (which reads `slam`):
//   slam: ObjectSlamConfig (octomap, objects, tracking, ...)
//   planner: PlannerConfig
//   active: ActiveConfig
//   sim: SimRobotConfig (sensor, executor, self filter)
//   run: RunConfig (opo run: floor estimate, cluster scores, plan selection)
// In the simulator, slam.track false maps with the true poses (the robot reports them as a
// drift-free localisation).
struct SimConfig {
  ObjectSlamConfig slam;
  PlannerConfig planner;
  ActiveConfig active;
  SimRobotConfig sim;
  RunConfig run;  // opo run: the floor, the clusters' scores, which get plans
  Status validate() const;
};
void read_config(const yaml::Reader& r, SimConfig* c);
void write_config(ConfigWriter& w, const SimConfig& c);
// Reads `path` into *c (keys present override), validated; errors name file:line:key.
Status load_config_file(const std::string& path, SimConfig* c);

using SimPhase = ActivePhase;

struct SimFrameRecord {
  double t_s = 0.0;
  SimPhase phase = SimPhase::kLookAround;
  int target_index = -1;  // observation round, -1 during the look-around
  RobotConfig config_true = RobotConfig::Zero();
  Eigen::Isometry3d T_world_camera_true = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_world_camera_used = Eigen::Isometry3d::Identity();  // pose given to mapping
  Eigen::Isometry3d T_world_camera_odom = Eigen::Isometry3d::Identity();  // chassis odometry + exact arm
  bool tracking_fallback = false;  // the tracker could not place the frame: not mapped
  std::string tracking_status = "true_pose";  // true_pose | initialised | tracked | odometry_only | fallback
  std::string tracking_failure;
  std::string tracking_failure_kind = "none";  // the tracker's failure test (track_failure_name)
  int tracking_valid_points = 0;
  SensorStats sensor;
  bool target_complete = false;  // the target's true boxes entirely inside the image
  bool collision = false;        // the chassis footprint overlaps a true object box
  bool floor_contact = false;    // an arm sphere reaches below the floor (z < r) or the camera below z = 0
};

struct SimTargetRecord {
  GravityBox cluster_box;              // estimated cluster box the plan was made for
  std::vector<std::string> truth_ids;  // true objects inside it
  bool planned = false;
  std::string status;                  // "ok", the planner's message or the contact
  std::string contact;                 // the robot stopped at an obstacle; empty: none
  bool plan_complete = false;          // ActiveTarget::plan_complete
  std::string incomplete_reason;
  bool plan_infeasible = false;        // ActiveTarget::plan_infeasible
  int replans = 0;                     // ActiveTarget::replans, and why
  std::vector<std::string> replan_reasons;
  double planning_time_s = 0.0, execution_time_s = 0.0, chassis_path_length_m = 0.0;
  int frames = 0;
  std::vector<std::string> plans_json;  // ActiveTarget::plans_json
};

struct SimRun {
  std::string scene, method;
  std::string fidelity = "full";   // the config's sim.fidelity
  bool true_poses = true;          // mapping used the true camera poses
  int tracking_fallbacks = 0;      // frames the tracker fell back on (not mapped)
  int tracking_odometry_only = 0;  // frames of new ground placed by the odometry alone (mapped)
  int tracking_structural_yaw = 0; // tracked frames whose yaw the walls' directions measured
  int tracking_wall_position = 0;  // frames whose x, y the walls' offsets corrected
  std::vector<SimFrameRecord> frames;
  std::vector<SimTargetRecord> targets;
  std::shared_ptr<OccupancyMap> occupancy;
  std::shared_ptr<ObjectMap> objects;  // finalised
  double planning_time_s = 0.0, execution_time_s = 0.0, look_around_time_s = 0.0;
  double chassis_path_length_m = 0.0;  // true path over the observation rounds
  double wall_time_s = 0.0;
  // Per-stage wall time summed over frames (ms): rendering, sensor model, tracking, OctoMap, objects.
  double ms_render = 0, ms_sensor = 0, ms_tracking = 0, ms_octomap = 0, ms_objects = 0;
};

// The run's camera trajectories, one pose per frame: true, used for mapping, odometry.
struct SimTrajectories {
  std::vector<double> t_s;
  std::vector<Eigen::Isometry3d> truth, used, odometry;
};
SimTrajectories sim_trajectories(const SimRun& run);

// Called for every frame (after mapping it) with the sensed frame, its pose the one mapped with.
using SimFrameSink =
    std::function<Status(const RgbdFrame& frame, const std::optional<Eigen::Isometry3d>& odometry_T_world_camera)>;
// Progress: a short human-readable line per event.
using SimProgress = std::function<void(const std::string& line)>;

Result<SimRun> run_closed_loop(const Scene& scene, const SimConfig& config, const SimProgress& progress = nullptr,
                               const SimFrameSink& sink = nullptr);

// All 8 corners of `box` project into the image in front of the camera.
bool box_inside_image(const PinholeCamera& K, const Eigen::Isometry3d& T_world_camera, const GravityBox& box);

}  // namespace opo
