// Offline mapping of a dataset (the `opo map` pipeline as a library call): every frame into the
// OctoMap, its object clusters into the object map, with per-stage timing and progress.
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include "opo/datasets/tum.h"
#include "opo/mapping/object_map.h"
#include "opo/mapping/occupancy_map.h"

namespace opo {

struct OfflineMappingConfig {
  OccupancyMapConfig occupancy;
  ObjectMapConfig objects;
};

struct OfflineMappingResult {
  std::unique_ptr<OccupancyMap> occupancy;
  std::unique_ptr<ObjectMap> objects;
  std::vector<Eigen::Isometry3d> trajectory;  // T_world_camera of the mapped frames
  std::vector<double> timestamps_s;
  int frames_without_pose = 0;
  double ms_load = 0, ms_octomap = 0, ms_objects = 0, total_s = 0;  // sums over frames
};

// Uses the dataset's ground-truth poses. A corrupt image stops the run with its message.
// progress(i, n, fps) is called after every frame when given.
Result<OfflineMappingResult> map_dataset_with_groundtruth(
    const TumDataset& dataset, const OfflineMappingConfig& config,
    const std::function<void(std::size_t, std::size_t, double)>& progress = nullptr);

}  // namespace opo
