// A recording mapped with ObjectSlam (the `opo map` pipeline as a library call): every frame of a
// TUM-layout dataset through ObjectSlam::process, with per-stage timing and progress.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "opo/datasets/tum.h"
#include "opo/slam/object_slam.h"

namespace opo {

struct RecordingRun {
  std::unique_ptr<ObjectSlam> slam;  // finalised
  std::vector<TrackResult> tracking;  // per frame, when tracked
  // Per dataset frame: the pose it was mapped at; nullopt when it was not mapped (no pose, or a
  // tracking fallback).
  std::vector<std::optional<Eigen::Isometry3d>> mapped_pose;
  double ms_load = 0, total_s = 0;
};

// Maps the dataset frame by frame: tracked when config.track (with the recording's odometry as
// the prior when it has odometry.txt; the first frame at its ground-truth pose when it has one, so the map shares the motion-capture world frame with
// gravity along -z; otherwise a level camera at the origin), else with the ground-truth poses
// (frames without one are skipped and counted). With 2-D detections in the dataset, a frame
// without any has no objects. A corrupt image stops the run with its message.
// progress(i, n, fps) is called after every frame when given.
Result<RecordingRun> map_recording(const TumDataset& dataset, ObjectSlamConfig config,
                                   const std::function<void(std::size_t, std::size_t, double)>& progress = nullptr);

// World points of the recording at the poses its frames were mapped with: up to max_frames
// mapped frames spread evenly over it, every pixel_stride-th pixel and row, depth within the
// SLAM's range. What the floor estimate (opo run) fits.
Result<std::vector<Eigen::Vector3d>> mapped_points(const TumDataset& dataset, const RecordingRun& run, int max_frames,
                                                   int pixel_stride);

}  // namespace opo
