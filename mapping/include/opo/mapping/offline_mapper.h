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

// mapping.yaml: {octomap: {resolution_m, max_range_m, pixel_stride}, objects: {voxel_m,
// association_distance_m, min_cluster_points, min_object_height_m, min_observations,
// min_detection_score, cluster_gap_m, crop_pixel_stride, sdf_voxel_m, sdf_truncation_m,
// sdf_margin_m}, segmentation: {... as opo segment's config}}; every key optional, unknown keys
// are errors.
Result<OfflineMappingConfig> load_mapping_config(const std::string& path);
std::string mapping_config_to_yaml(const OfflineMappingConfig& c);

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
