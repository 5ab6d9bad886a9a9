#include "opo/mapping/offline_mapper.h"

#include <chrono>

namespace opo {

Result<OfflineMappingResult> map_dataset_with_groundtruth(
    const TumDataset& ds, const OfflineMappingConfig& cfg,
    const std::function<void(std::size_t, std::size_t, double)>& progress) {
  using Clock = std::chrono::steady_clock;
  auto ms_since = [](Clock::time_point t) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
  };
  OfflineMappingResult r;
  r.occupancy = std::make_unique<OccupancyMap>(cfg.occupancy);
  ObjectMapConfig ocfg = cfg.objects;
  ocfg.detections_only = ocfg.detections_only || ds.has_detections;
  r.objects = std::make_unique<ObjectMap>(ocfg);
  const auto t0 = Clock::now();
  for (std::size_t i = 0; i < ds.frames.size(); ++i) {
    auto t = Clock::now();
    auto frame = load_tum_frame(ds, i);
    if (!frame) return Status(StatusCode::kInternal, frame.status().message());
    if (!frame->T_world_camera) {
      ++r.frames_without_pose;
      continue;
    }
    const Eigen::Isometry3d T = *frame->T_world_camera;
    const PointCloud cloud = depth_to_cloud(*frame, ds.intrinsics);
    r.ms_load += ms_since(t);
    t = Clock::now();
    r.occupancy->insert(cloud, T);
    r.ms_octomap += ms_since(t);
    t = Clock::now();
    for (const FrameObject& fo : extract_frame_objects(*frame, ds.intrinsics, T, ocfg)) {
      r.objects->integrate(fo, &*frame, &ds.intrinsics, &T);
    }
    r.ms_objects += ms_since(t);
    r.trajectory.push_back(T);
    r.timestamps_s.push_back(frame->timestamp_s);
    if (progress) {
      const double s = std::chrono::duration<double>(Clock::now() - t0).count();
      progress(i + 1, ds.frames.size(), (i + 1) / std::max(s, 1e-9));
    }
  }
  r.objects->finalize();
  r.total_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return r;
}

}  // namespace opo
