// Object SLAM (paper §7.1): the one per-frame step shared by `opo map`, the simulator and a
// robot. Each RGB-D frame is
//   1. placed: tracked against the surfel model (odometry prior when given), or at the pose the
//      frame brings (ground truth, motion capture) when tracking is off;
//   2. fused into the OctoMap (free space and obstacles for the planner);
//   3. cut into frame objects (instance masks, 2-D detections or geometric segmentation) that
//      are associated with and fused into the object map.
// A frame the tracker cannot place (a fallback) keeps the prediction in the trajectory but is not
// mapped. ObjectSlam owns the maps and the trajectory; data flows in through process() only.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <vector>

#include "opo/core/camera.h"
#include "opo/core/config.h"
#include "opo/core/status.h"
#include "opo/mapping/object_map.h"
#include "opo/mapping/occupancy_map.h"
#include "opo/perception/rgbd.h"
#include "opo/tracking/tracker.h"

namespace opo {

struct ObjectSlamConfig {
  // true: the camera is tracked (the first frame at the pose it brings, else at the odometry,
  // else a level camera at the origin); false: every frame's own pose is used (frames without
  // one are skipped).
  bool track = true;
  double min_depth_m = 0.3;  // depth mapped into the OctoMap and the objects
  double max_depth_m = 8.0;
  OccupancyMapConfig octomap;
  ObjectMapConfig objects;
  TrackerConfig tracking;
  Status validate() const;
};
void read_config(const yaml::Reader& r, ObjectSlamConfig* c);
void write_config(ConfigWriter& w, const ObjectSlamConfig& c);

enum class SlamFrameStatus {
  kMapped,     // placed and fused into the maps
  kFallback,   // the tracker could not place it: in the trajectory at the prediction, not mapped
  kNoPose,     // tracking off and the frame has no pose: skipped
};

struct SlamStep {
  SlamFrameStatus status = SlamFrameStatus::kNoPose;
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  std::optional<TrackResult> tracking;  // when tracked
  double ms_tracking = 0, ms_cloud = 0, ms_octomap = 0, ms_objects = 0;
  bool mapped() const { return status == SlamFrameStatus::kMapped; }
};

// Counts over the processed frames.
struct SlamCounters {
  int frames = 0, mapped = 0, fallbacks = 0, without_pose = 0;
  int odometry_only = 0;    // tracked frames of new ground placed by the odometry alone (mapped)
  int structural_yaw = 0;   // tracked frames whose yaw the walls' directions measured
  int wall_position = 0;    // placed frames whose x, y the walls' offsets corrected
  double ms_tracking = 0, ms_cloud = 0, ms_octomap = 0, ms_objects = 0;
};

// A level camera at the origin looking along +x (camera y down = world -z): where tracking
// starts when nothing else places the first frame.
Eigen::Isometry3d level_camera_at_origin();

class ObjectSlam {
 public:
  explicit ObjectSlam(const ObjectSlamConfig& config);
  ~ObjectSlam();
  ObjectSlam(const ObjectSlam&) = delete;
  ObjectSlam& operator=(const ObjectSlam&) = delete;

  // One frame. `odometry_T_world_camera`: the odometry's camera pose in its own frame (chassis
  // odometry and arm encoders through the robot model); only its motion between frames is used.
  SlamStep process(const RgbdFrame& frame, const PinholeCamera& camera,
                   const std::optional<Eigen::Isometry3d>& odometry_T_world_camera = std::nullopt);

  // Prunes rarely seen objects and refits the boxes; call once, after the last frame.
  void finalize();

  const ObjectSlamConfig& config() const { return config_; }
  const OccupancyMap& octomap() const { return *octomap_; }
  const ObjectMap& objects() const { return *objects_; }
  std::shared_ptr<OccupancyMap> shared_octomap() const { return octomap_; }
  std::shared_ptr<ObjectMap> shared_objects() const { return objects_; }
  // Every frame with a pose (fallbacks at their prediction), in order.
  const std::vector<Eigen::Isometry3d>& trajectory() const { return trajectory_; }
  const std::vector<double>& timestamps_s() const { return timestamps_s_; }
  const SlamCounters& counters() const { return counters_; }

 private:
  ObjectSlamConfig config_;
  std::shared_ptr<OccupancyMap> octomap_;
  std::shared_ptr<ObjectMap> objects_;
  std::unique_ptr<Tracker> tracker_;
  std::vector<Eigen::Isometry3d> trajectory_;
  std::vector<double> timestamps_s_;
  SlamCounters counters_;
};

}  // namespace opo
