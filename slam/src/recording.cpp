#include "opo/slam/recording.h"

#include <algorithm>
#include <chrono>

#include "opo/perception/rgbd.h"

namespace opo {

Result<RecordingRun> map_recording(const TumDataset& ds, ObjectSlamConfig config,
                                   const std::function<void(std::size_t, std::size_t, double)>& progress) {
  using Clock = std::chrono::steady_clock;
  config.objects.detections_only = config.objects.detections_only || ds.has_detections;
  RecordingRun run;
  run.slam = std::make_unique<ObjectSlam>(config);
  const auto t0 = Clock::now();
  for (std::size_t i = 0; i < ds.frames.size(); ++i) {
    const auto t = Clock::now();
    auto frame = load_tum_frame(ds, i);
    if (!frame) return Status(StatusCode::kInternal, frame.status().message());
    run.ms_load += std::chrono::duration<double, std::milli>(Clock::now() - t).count();
    SlamStep step = run.slam->process(*frame, ds.intrinsics, ds.frames[i].odometry_T_world_camera);
    if (step.tracking) run.tracking.push_back(std::move(*step.tracking));
    run.mapped_pose.push_back(step.mapped() ? std::optional<Eigen::Isometry3d>(step.T_world_camera) : std::nullopt);
    if (progress) {
      const double s = std::chrono::duration<double>(Clock::now() - t0).count();
      progress(i + 1, ds.frames.size(), (i + 1) / std::max(s, 1e-9));
    }
  }
  run.slam->finalize();
  run.total_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return run;
}

Result<std::vector<Eigen::Vector3d>> mapped_points(const TumDataset& ds, const RecordingRun& run, int max_frames,
                                                   int pixel_stride) {
  std::vector<std::size_t> mapped;
  for (std::size_t i = 0; i < run.mapped_pose.size() && i < ds.frames.size(); ++i)
    if (run.mapped_pose[i]) mapped.push_back(i);
  std::vector<Eigen::Vector3d> out;
  if (mapped.empty() || max_frames < 1 || pixel_stride < 1) return out;
  const std::size_t n = std::min<std::size_t>(mapped.size(), static_cast<std::size_t>(max_frames));
  const ObjectSlamConfig& cfg = run.slam->config();
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = mapped[k * mapped.size() / n];
    auto frame = load_tum_frame(ds, i);
    if (!frame) return Status(StatusCode::kInternal, frame.status().message());
    const PointCloud cloud = depth_to_cloud(*frame, ds.intrinsics, cfg.min_depth_m, cfg.max_depth_m);
    const Eigen::Isometry3d& T = *run.mapped_pose[i];
    for (int v = 0; v < cloud.height; v += pixel_stride)
      for (int u = 0; u < cloud.width; u += pixel_stride) {
        const Eigen::Vector3f& p = cloud.points[static_cast<std::size_t>(v) * cloud.width + u];
        if (p.allFinite()) out.push_back(T * p.cast<double>());
      }
  }
  return out;
}

}  // namespace opo
