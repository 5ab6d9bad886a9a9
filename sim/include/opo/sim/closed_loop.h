// Closed-loop active object mapping in the simulator (paper Fig. 10): look around at the start
// pose -> map -> nearest unexplored object cluster -> plan (opo or orbit) -> execute while
// mapping -> repeat until every cluster has been observed -> final object map.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "opo/mapping/object_map.h"
#include "opo/mapping/occupancy_map.h"
#include "opo/mapping/offline_mapper.h"
#include "opo/planning/planner.h"
#include "opo/sim/executor.h"
#include "opo/sim/scene.h"
#include "opo/sim/sensor.h"

namespace opo {

struct SimConfig {
  PlanMethod method = PlanMethod::kOpo;
  SensorModelConfig sensor;
  ExecutorConfig executor;
  OfflineMappingConfig mapping = [] {
    OfflineMappingConfig m;
    m.occupancy.resolution_m = 0.05;
    m.occupancy.pixel_stride = 4;   // 19 200 rays per frame: the room is fully covered within a few frames
    m.occupancy.max_range_m = 5.0;
    m.objects.association_distance_m = 0.25;  // same-label neighbours (chairs) stay apart
    m.objects.min_observations = 5;
    m.objects.cluster_gap_m = 0.5;            // partial early boxes underestimate extents
    m.objects.sdf_voxel_m = 0.04;             // room-sized objects (a bed, an SUV): 8x fewer voxels
    m.objects.sdf_truncation_m = 0.1;
    // Object landmarks from the instance masks (occluded, truncated, huge and tiny boxes skipped;
    // objects seen 30 times whose box stopped growing). Off: measured, they make the estimated
    // poses worse in every scene (bedroom ATE 0.056 / 0.017 m ours / orbit with them against
    // 0.023 / 0.018 without; see README "Tracking"). `opo sim --object-landmarks` turns them on.
    m.object_landmarks = false;
    m.landmark_min_observations = 30;
    m.landmarks.planar = true;
    m.landmarks.motion_sigma_m = 0.002;
    m.landmarks.motion_sigma_rad = 0.002;
    m.landmarks.anchor_sigma_m = 0.005;
    m.landmarks.anchor_sigma_rad = 0.005;
    return m;
  }();
  PlannerConfig planner;
  // Mapping poses: the tracker's (odometry prior + frame-to-model ICP, first frame at the known
  // start pose) by default; true poses when set. With estimated poses the planner starts from the
  // estimated chassis pose, and the robot executes the plan open loop from where it really is.
  bool use_true_poses = false;
  TrackerConfig tracking = [] {
    TrackerConfig t = tracker_config_with_odometry();
    t.max_range_m = 5.0;
    // Structural yaw from the walls (the vertical planes that bound the space seen), weighed by
    // the Kalman gain (README "Tracking"); `opo sim --structural-yaw all|off` changes it.
    t.manhattan_sigma_rad = 0.005;
    t.manhattan_walls_only = true;
    t.manhattan_process_sigma_rad = 4e-4;  // the simulator odometry's yaw noise, ~0.02 deg per frame
    // Structural position from the walls' offsets (README "Tracking"); `--structural-position off`.
    t.wall_position = true;
    t.wall_position_process_floor_m = 1e-3;  // per frame: the odometry's 2 % of a step of up to 5 cm
    return t;
  }();
  // Self-filter (as robot_self_filter does on a real robot): depth pixels of the robot's own body,
  // which the encoders and the robot model place exactly relative to the camera, are removed
  // (grown by this many pixels for the model's edges) before tracking and mapping. Without it
  // the arm in view drags the tracker along with the camera and enters the OctoMap as an obstacle.
  bool self_filter = true;
  int self_filter_padding_px = 2;
  double look_around_turn_rad = 6.283185307179586;  // chassis turn in place at the start
  int look_around_states = 73;
  double look_around_min_duration_s = 30.0;  // slow turn: every object gets complete views

  int max_targets = 10;                 // safety cap on plan/execute rounds
  double explored_margin_m = 0.3;       // a cluster whose centre lies in an observed target box
                                        // inflated by this much counts as explored
  // Occupied voxels lower than this are not obstacles for the planner: the floor's depth noise
  // (sigma 3.5 cm at 5 m) leaves speckle voxels just above it.
  double obstacle_min_height_m = 0.15;
  int min_observations_for_target = 3;  // map objects seen fewer times are not planned for
};

enum class SimPhase { kLookAround, kObservation };

struct SimFrameRecord {
  double t_s = 0.0;
  SimPhase phase = SimPhase::kLookAround;
  int target_index = -1;               // observation round, -1 during the look-around
  RobotConfig config_true = RobotConfig::Zero();
  Eigen::Isometry3d T_world_camera_true = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_world_camera_used = Eigen::Isometry3d::Identity();  // pose given to mapping
  Eigen::Isometry3d T_world_camera_odom = Eigen::Isometry3d::Identity();  // chassis odometry + exact arm
  bool tracking_fallback = false;      // the tracker could not place the frame: not mapped
  // Estimated poses only: the tracker's verdict, why it fell back, its valid points.
  std::string tracking_status = "true_pose";  // true_pose | initialised | tracked | odometry_only | fallback
  std::string tracking_failure;
  int tracking_valid_points = 0;
  SensorStats sensor;                  // the sensor model's pixel counts (robot pixels, image motion, ...)
  bool target_complete = false;        // the target's true boxes entirely inside the image
  bool collision = false;              // the chassis footprint overlaps a true object box
  bool floor_contact = false;          // an arm sphere reaches below the floor (z < r) or the camera below z = 0
};

struct SimTargetRecord {
  GravityBox cluster_box;              // estimated cluster box the plan was made for
  std::vector<std::string> truth_ids;  // true objects inside it
  bool planned = false;
  std::string status;                  // "ok" or the planner's message
  double planning_time_s = 0.0, execution_time_s = 0.0, chassis_path_length_m = 0.0;
  int frames = 0;
};

struct SimRun {
  std::string scene, method;
  bool true_poses = true;              // mapping used the true camera poses
  int tracking_fallbacks = 0;          // frames the tracker fell back on (not mapped)
  int tracking_odometry_only = 0;      // frames of new ground placed by the odometry alone (mapped)
  int tracking_structural_yaw = 0;     // tracked frames whose yaw the walls' directions measured
  int tracking_wall_position = 0;      // frames whose x, y the walls' offsets corrected
  int landmark_boxes = 0;              // object box factors used by the landmark window
  std::vector<SimFrameRecord> frames;
  std::vector<SimTargetRecord> targets;
  std::shared_ptr<OccupancyMap> occupancy;
  std::shared_ptr<ObjectMap> objects;  // finalised
  double planning_time_s = 0.0, execution_time_s = 0.0, look_around_time_s = 0.0;
  double chassis_path_length_m = 0.0;  // true path over the observation rounds
  double wall_time_s = 0.0;
  // Per-stage wall time summed over frames (ms): rendering, sensor model, OctoMap, objects.
  double ms_render = 0, ms_sensor = 0, ms_tracking = 0, ms_octomap = 0, ms_objects = 0;
};

// The run's camera trajectories, one pose per frame: true, used for mapping, odometry.
struct SimTrajectories {
  std::vector<double> t_s;
  std::vector<Eigen::Isometry3d> truth, used, odometry;
};
SimTrajectories sim_trajectories(const SimRun& run);

// Called for every frame (after mapping it) with the sensed frame; for saving frames.
using SimFrameSink = std::function<Status(const RgbdFrame& frame, const SimFrameRecord& record)>;
// Progress: a short human-readable line per event.
using SimProgress = std::function<void(const std::string& line)>;

Result<SimRun> run_closed_loop(const Scene& scene, const SimConfig& config, const SimProgress& progress = nullptr,
                               const SimFrameSink& sink = nullptr);

// All 8 corners of `box` project into the image in front of the camera.
bool box_inside_image(const PinholeCamera& K, const Eigen::Isometry3d& T_world_camera, const GravityBox& box);

}  // namespace opo
