#include "opo/eval/recording_metrics.h"

#include <algorithm>

#include "opo/eval/trajectory_metrics.h"

namespace opo {
namespace {

json::Json per_frame_json(const std::vector<TrackResult>& tracking, const std::vector<double>& stamps) {
  json::Json frames = json::Json::array();
  for (std::size_t i = 0; i < tracking.size(); ++i) {
    const TrackResult& tr = tracking[i];
    json::Json f = {{"t", stamps[i]}, {"status", track_status_name(tr.status)}, {"inlier_fraction", tr.inlier_fraction},
                    {"rmse_m", tr.rmse_m}, {"valid_points", tr.valid_points}};
    f["min_eigenvalue"] = tr.min_eigenvalue;
    if (!tr.failure.empty()) f["failure"] = tr.failure;
    frames.push_back(f);
  }
  return frames;
}

// The recording's frames that have the pose `field` (ground truth, odometry): stamps and poses.
void stamped_poses(const TumDataset& ds, std::optional<Eigen::Isometry3d> TumFrameRef::*field, std::vector<double>* t,
                   std::vector<Eigen::Isometry3d>* poses) {
  for (const TumFrameRef& f : ds.frames)
    if (const auto& p = f.*field) {
      t->push_back(f.timestamp_s);
      poses->push_back(*p);
    }
}

}  // namespace

json::Json recording_tracking_json(const TumDataset& ds, const RecordingRun& run, std::string* warning) {
  const ObjectSlam& slam = *run.slam;
  const std::vector<double>& stamps = slam.timestamps_s();
  json::Json tracking = {{"frames", run.tracking.size()},
                         {"fallback_frames", slam.counters().fallbacks},
                         {"tracking_ms_per_frame", slam.counters().ms_tracking / std::max<double>(1, run.tracking.size())},
                         {"odometry", ds.has_odometry},
                         {"odometry_only_frames", slam.counters().odometry_only},
                         {"structural_yaw_frames", slam.counters().structural_yaw},
                         {"wall_position_frames", slam.counters().wall_position},
                         {"per_frame", per_frame_json(run.tracking, stamps)}};
  if (!ds.has_groundtruth) return tracking;
  std::vector<double> gt_t;
  std::vector<Eigen::Isometry3d> gt;
  stamped_poses(ds, &TumFrameRef::T_world_camera, &gt_t, &gt);
  auto ate = absolute_trajectory_error(gt_t, gt, stamps, slam.trajectory());
  if (!ate) {
    if (warning) *warning = "no ATE: " + ate.status().message();
    return tracking;
  }
  const RpeResult rpe = relative_pose_error(gt_t, gt, stamps, slam.trajectory(), 1.0);
  tracking["ate_rmse_m"] = ate->rmse_m;
  tracking["ate_mean_m"] = ate->mean_m;
  tracking["ate_median_m"] = ate->median_m;
  tracking["ate_max_m"] = ate->max_m;
  tracking["ate_pairs"] = ate->pairs;
  tracking["rpe_1s_trans_rmse_m"] = rpe.trans_rmse_m;
  tracking["rpe_1s_rot_rmse_deg"] = rpe.rot_rmse_deg;
  if (ds.has_odometry) {  // the odometry alone, for what tracking adds
    std::vector<double> od_t;
    std::vector<Eigen::Isometry3d> od;
    stamped_poses(ds, &TumFrameRef::odometry_T_world_camera, &od_t, &od);
    if (auto odo = absolute_trajectory_error(gt_t, gt, od_t, od)) tracking["odometry_ate_rmse_m"] = odo->rmse_m;
  }
  return tracking;
}

}  // namespace opo
