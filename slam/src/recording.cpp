#include "opo/slam/recording.h"

#include <algorithm>
#include <chrono>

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
    if (progress) {
      const double s = std::chrono::duration<double>(Clock::now() - t0).count();
      progress(i + 1, ds.frames.size(), (i + 1) / std::max(s, 1e-9));
    }
  }
  run.slam->finalize();
  run.total_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return run;
}

}  // namespace opo
