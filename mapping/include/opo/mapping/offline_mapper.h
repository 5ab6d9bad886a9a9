// Offline mapping of a dataset (the `opo map` pipeline as a library call): every frame into the
// OctoMap, its object clusters into the object map, with per-stage timing and progress.
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include "opo/datasets/tum.h"
#include "opo/mapping/object_map.h"
#include "opo/mapping/occupancy_map.h"
#include "opo/mapping/object_landmarks.h"
#include "opo/mapping/tracker.h"

namespace opo {

struct OfflineMappingConfig {
  OccupancyMapConfig occupancy;
  ObjectMapConfig objects;
  TrackerConfig tracking;
  // Object landmarks in the tracking (mapped objects seen >= landmark_min_observations times);
  // mapping.yaml tracking.object_landmarks: true turns them on.
  bool object_landmarks = false;  // measured: hurts on the cabinet keyframes (loose YOLO boxes), see README
  int landmark_min_observations = 5;
  LandmarkWindowConfig landmarks;
};

// mapping.yaml: {octomap: {resolution_m, max_range_m, pixel_stride}, objects: {voxel_m,
// association_distance_m, min_cluster_points, min_object_height_m, min_observations,
// min_detection_score, cluster_gap_m, crop_pixel_stride, sdf_voxel_m, sdf_truncation_m,
// sdf_margin_m}, tracking: {object_landmarks, landmark_min_observations, landmark_box_sigma_px,
// landmark_window, photometric_weight, max_range_m}, segmentation: {... as opo segment's
// config}}; every key optional, unknown keys are errors.
Result<OfflineMappingConfig> load_mapping_config(const std::string& path);
std::string mapping_config_to_yaml(const OfflineMappingConfig& c);

struct OfflineMappingResult {
  std::unique_ptr<OccupancyMap> occupancy;
  std::unique_ptr<ObjectMap> objects;
  std::vector<Eigen::Isometry3d> trajectory;  // T_world_camera of every frame with a pose (tracked: fallbacks too)
  std::vector<double> timestamps_s;
  int frames_without_pose = 0;
  bool tracked = false;                 // poses from the tracker (else ground truth)
  std::vector<TrackResult> tracking;    // per frame, when tracked
  int tracking_fallbacks = 0;           // frames the tracker could not place: not mapped
  int landmark_boxes = 0;               // object box factors used by the landmark window
  double ms_load = 0, ms_tracking = 0, ms_octomap = 0, ms_objects = 0, total_s = 0;  // sums over frames
};

// Where the tracker places the first frame of a dataset: at its ground-truth pose when it has
// one (the map then shares the motion-capture world frame, with gravity along -z), otherwise a
// level camera at the origin looking along +x (camera y down = world -z).
Eigen::Isometry3d initial_tracking_pose(const TumDataset& dataset);

// Maps with the dataset's ground-truth poses (frames without one are skipped and counted) or,
// with use_groundtruth_poses false, with the tracker's poses: frames the tracker falls back on are
// not folded into the maps. A corrupt image stops the run with its message. progress(i, n, fps)
// is called after every frame when given.
Result<OfflineMappingResult> map_dataset(
    const TumDataset& dataset, const OfflineMappingConfig& config, bool use_groundtruth_poses,
    const std::function<void(std::size_t, std::size_t, double)>& progress = nullptr);
inline Result<OfflineMappingResult> map_dataset_with_groundtruth(
    const TumDataset& dataset, const OfflineMappingConfig& config,
    const std::function<void(std::size_t, std::size_t, double)>& progress = nullptr) {
  return map_dataset(dataset, config, true, progress);
}

}  // namespace opo
