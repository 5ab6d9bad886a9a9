#include "opo/slam/object_slam.h"

#include <chrono>

#include "opo/core/config_fields.h"

namespace opo {
namespace {

template <class C, class V>
void visit_fields(C& c, V& v) {
  v("track", c.track);
  v("min_depth_m", c.min_depth_m, config::non_negative());
  v("max_depth_m", c.max_depth_m, config::positive());
  v.require(c.max_depth_m > c.min_depth_m, "max_depth_m", "must exceed min_depth_m");
  v("octomap", c.octomap);
  v("objects", c.objects);
  v("tracking", c.tracking);
}

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point* t) {
  const auto now = Clock::now();
  const double ms = std::chrono::duration<double, std::milli>(now - *t).count();
  *t = now;
  return ms;
}

}  // namespace

OPO_CONFIG_IO(ObjectSlamConfig, visit_fields)

Eigen::Isometry3d level_camera_at_origin() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // columns: camera x, y, z in the world
  return T;
}

ObjectSlam::ObjectSlam(const ObjectSlamConfig& config)
    : config_(config),
      octomap_(std::make_shared<OccupancyMap>(config.octomap)),
      objects_(std::make_shared<ObjectMap>(config.objects)),
      tracker_(config.track ? std::make_unique<Tracker>(config.tracking) : nullptr) {}

ObjectSlam::~ObjectSlam() = default;

SlamStep ObjectSlam::process(const RgbdFrame& frame, const PinholeCamera& K,
                             const std::optional<Eigen::Isometry3d>& odometry) {
  SlamStep step;
  ++counters_.frames;
  auto t = Clock::now();
  if (tracker_) {
    // The first frame starts at the pose it brings, else at the odometry, else level at the origin.
    const std::optional<Eigen::Isometry3d> initial =
        frame.T_world_camera ? frame.T_world_camera
                             : (odometry ? std::nullopt : std::optional<Eigen::Isometry3d>(level_camera_at_origin()));
    TrackResult tr = tracker_->track(frame, K, odometry, initial);
    step.T_world_camera = tr.T_world_camera;
    step.status = tr.ok() ? SlamFrameStatus::kMapped : SlamFrameStatus::kFallback;
    if (tr.status == TrackStatus::kOdometryOnly) ++counters_.odometry_only;
    if (tr.status == TrackStatus::kTracked && tr.manhattan_normals > 0) ++counters_.structural_yaw;
    if (tr.ok() && tr.wall_position_walls > 0) ++counters_.wall_position;
    step.tracking = std::move(tr);
    step.ms_tracking = ms_since(&t);
    counters_.ms_tracking += step.ms_tracking;
  } else if (frame.T_world_camera) {
    step.T_world_camera = *frame.T_world_camera;
    step.status = SlamFrameStatus::kMapped;
  } else {
    ++counters_.without_pose;
    return step;
  }
  trajectory_.push_back(step.T_world_camera);
  timestamps_s_.push_back(frame.timestamp_s);
  if (!step.mapped()) {
    ++counters_.fallbacks;
    return step;
  }
  ++counters_.mapped;
  const Eigen::Isometry3d& T = step.T_world_camera;
  const PointCloud cloud = depth_to_cloud(frame, K, config_.min_depth_m, config_.max_depth_m);
  step.ms_cloud = ms_since(&t);
  octomap_->insert(cloud, T);
  step.ms_octomap = ms_since(&t);
  for (const FrameObject& fo : extract_frame_objects(frame, K, T, config_.objects)) objects_->integrate(fo, &frame, &K, &T);
  step.ms_objects = ms_since(&t);
  counters_.ms_cloud += step.ms_cloud;
  counters_.ms_octomap += step.ms_octomap;
  counters_.ms_objects += step.ms_objects;
  return step;
}

void ObjectSlam::finalize() { objects_->finalize(); }

}  // namespace opo
