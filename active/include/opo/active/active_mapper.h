// The active object-mapping loop (paper Fig. 10): look around at the start pose while mapping,
// then repeatedly pick the nearest unexplored object cluster, plan an observation of it (the
// optimised whole-body plan or the orbiting baseline) against the OctoMap, and execute it while
// mapping, until every cluster has been observed. Runs against any Robot; the SLAM is the
// caller's ObjectSlam, which holds the maps afterwards (finalised).
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "opo/active/robot.h"
#include "opo/core/box.h"
#include "opo/core/config.h"
#include "opo/planning/distance_field.h"
#include "opo/planning/planner.h"
#include "opo/planning/planner_config.h"
#include "opo/slam/object_slam.h"

namespace opo {

struct ActiveConfig {
  PlanMethod method = PlanMethod::kOpo;
  double look_around_turn_rad = 6.283185307179586;  // chassis turn in place at the start
  int look_around_states = 73;
  double look_around_min_duration_s = 30.0;  // slow turn: every object gets complete views
  int max_targets = 10;                      // cap on plan / execute rounds
  // A cluster whose centre lies in an observed target box inflated by this much is explored.
  double explored_margin_m = 0.3;
  // Occupied voxels lower than this are not obstacles for the planner: the floor's depth noise
  // leaves speckle voxels just above it.
  double obstacle_min_height_m = 0.15;
  double obstacle_voxel_m = 0.05;            // the planner's distance field
  double workspace_margin_m = 0.5;           // distance field beyond the workspace's sides
  // A contact (Execution::contact_point) is mapped as occupied space: a disc of this radius
  // across the contact's normal, so that later plans keep clear of what the robot touched where
  // the camera never looked (a wall behind the arm). 0: contacts are not mapped.
  double contact_patch_radius_m = 0.3;
  int cluster_min_observations = 2;          // objects shaping the clusters
  int min_observations_for_target = 3;       // a target has one object seen this often
  // Replanning (the optimised method; the orbiting baseline runs as planned, as in the paper).
  // While a plan executes the loop watches it, every replan_check_period_s of robot time, and
  // stops it to plan again from where the robot is when: occupied space mapped since the plan
  // (at least replan_blocking_voxels voxels) lies in the way of the rest of it; the target's
  // cluster box has outgrown the box the plan was made for by replan_growth_m; or the camera has
  // lost the target's centre for view_lost_s where the plan had it in view. At most
  // max_replans_per_target times per target (docs/results.md, planner changes: the measurement);
  // after that, the plan stops short of newly mapped occupied space in its way.
  bool replan = true;
  double replan_check_period_s = 0.5;
  int max_replans_per_target = 2;
  int replan_blocking_voxels = 2;
  double replan_growth_m = 0.2;
  double view_lost_s = 1.0;
  Status validate() const;
};
void read_config(const yaml::Reader& r, ActiveConfig* c);
void write_config(ConfigWriter& w, const ActiveConfig& c);

enum class ActivePhase { kLookAround, kObservation };

struct ActiveFrame {
  double t_s = 0.0;
  ActivePhase phase = ActivePhase::kLookAround;
  int round = -1;  // observation round, -1 during the look-around
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();  // the pose mapped with
  std::optional<Eigen::Isometry3d> T_world_camera_odom;  // the robot's odometry, when it has one
  bool fallback = false;  // the tracker could not place the frame: not mapped
  // true_pose | initialised | tracked | odometry_only | fallback, why it fell back, valid points
  std::string tracking_status = "true_pose";
  std::string tracking_failure;
  std::string tracking_failure_kind = "none";  // track_failure_name(): the test it failed
  int tracking_valid_points = 0;
};

struct ActiveTarget {
  GravityBox cluster_box;  // the estimated cluster box the plan was made for
  bool planned = false;
  std::string status;      // "ok", the planner's message, or "contact: " and what the robot touched
  std::string contact;     // the robot stopped at an obstacle (Execution::contact); empty: none
  // The plan's own verdict (Plan::complete, Plan::incomplete_reason), before execution.
  bool plan_complete = false;
  std::string incomplete_reason;
  // Incomplete because the planner found no free pose that frames the object from some
  // directions (Plan::feasibility.infeasible()), not because the optimiser fell short.
  bool plan_infeasible = false;
  // Plans made again from where the robot was, and why (ActiveConfig::replan). The verdict
  // above is the last plan's; the times, path and frames are summed over all of them.
  int replans = 0;
  std::vector<std::string> replan_reasons;
  double planning_time_s = 0.0, execution_time_s = 0.0, chassis_path_length_m = 0.0;
  int frames = 0;
  // plan.json (plan_io.h) of every plan made for the target, the first and each replan, against
  // the map it was planned in.
  std::vector<std::string> plans_json;
};

struct ActiveRun {
  std::vector<ActiveFrame> frames;
  std::vector<ActiveTarget> targets;
  double planning_time_s = 0.0, execution_time_s = 0.0, look_around_time_s = 0.0;
  double chassis_path_length_m = 0.0;  // over the observation rounds
  double wall_time_s = 0.0;
};

// The planner's world: the floor-to-ceiling box the distance field covers (the room).
struct Workspace {
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();
};

class ActiveMapper {
 public:
  using Progress = std::function<void(const std::string& line)>;
  // Called for every frame after SLAM, with its pose set to the one mapped with.
  using FrameSink = std::function<Status(const RgbdFrame& frame, const ActiveFrame& record)>;

  ActiveMapper(Robot& robot, ObjectSlam& slam, const ActiveConfig& config, const PlannerConfig& planner,
               const Workspace& workspace, Progress progress = nullptr, FrameSink sink = nullptr);
  ~ActiveMapper();

  // Runs the whole loop; the SLAM's maps are finalised at the end.
  Result<ActiveRun> run();

  // The chassis pose the robot believes it is at: from the last camera pose of the SLAM and the
  // arm's encoders (the robot's own pose when it is localised, or before the first frame).
  Eigen::Vector3d estimated_chassis() const;

 private:
  Status look_around();
  // Plans for the nearest unexplored cluster and executes; false when none is left.
  Result<bool> observe_next(int round);
  const ObjectCluster* pick_target(const std::vector<ObjectCluster>& clusters, double* distance_m) const;
  bool explored(const GravityBox& box) const;
  bool confirmed(const ObjectCluster& c) const;
  std::shared_ptr<const DistanceField> distance_field() const;
  Result<Execution> execute(const Trajectory& traj, const Eigen::Vector3d& planned_from, double min_duration_s,
                            ActivePhase phase, int round);
  Result<FrameReply> on_frame(RobotFrame& frame, ActivePhase phase, int round);
  // Watching the executing plan (ActiveConfig::replan): starts it, and checks one frame; a
  // non-empty answer is why the plan must stop.
  struct PlanWatch;
  void watch(const Plan& plan, const GravityBox& box, bool may_replan);
  std::string check_watch(const RobotFrame& frame, const Eigen::Isometry3d& T_world_camera, bool fallback);
  void say(const std::string& line) const;

  Robot& robot_;
  ObjectSlam& slam_;
  ActiveConfig cfg_;
  PlannerConfig planner_;
  Workspace workspace_;
  Progress progress_;
  FrameSink sink_;
  ActiveRun run_;
  std::vector<GravityBox> explored_;
  std::unique_ptr<PlanWatch> watch_;  // while an observation plan executes and may be replanned
};

}  // namespace opo
