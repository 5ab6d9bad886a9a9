// Geometric object segmentation of one cloud: support-plane removal (RANSAC, gravity-aware when
// a gravity direction is given), then region growing over a neighbour graph whose edges join
// points that are close in 3-D and either smoothly curved or convex (LCCP's criterion on point
// normals). Concave creases — where touching objects meet — cut the graph, which is what plain
// Euclidean clustering cannot do.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "opo/core/config.h"
#include "opo/core/status.h"
#include "opo/perception/cloud.h"

namespace opo {

struct SegmentationConfig {
  // Neighbourhood: organised clouds use pixel neighbours, unorganised a voxel hash of this radius.
  double neighbor_radius_m = 0.015;
  int normal_window_px = 3;             // organised normals: (2w+1)^2 PCA window
  int normal_window_stride = 1;         // use every n-th pixel of that window (2: 2x faster, less stable)
  double max_edge_base_m = 0.006;       // edge length allowed: base + slope * depth^2
  double max_edge_depth_slope = 0.004;
  // Stage 1, smooth patches: neighbours join below this normal angle unless concave.
  double smooth_angle_deg = 8.0;
  double concavity_tolerance = 0.03;    // (n_a - n_b)·d̂ below -tol is concave
  // Stage 2, patches: adjacent patches merge when convex ((n_a - n_b)·d̂ > tol on centroids and
  // mean normals) or nearly parallel.
  double patch_smooth_angle_deg = 10.0;
  double patch_concavity_tolerance = 0.0;
  int min_patch_points = 40;
  int min_boundary_edges = 4;
  // Colour (when the cloud has it), as supervoxels use it: a strong colour step between
  // neighbours ends a patch; parallel patches of different mean colour do not merge.
  bool use_color = true;
  double color_edge_threshold = 70.0;   // RGB distance (0..441)
  double patch_color_threshold = 50.0;
  // Support plane.
  bool remove_support_plane = true;
  double plane_distance_m = 0.012;
  double plane_normal_angle_deg = 25.0;
  int plane_iterations = 300;
  int min_plane_points = 5000;
  std::optional<Eigen::Vector3d> gravity_up;  // when known: the plane normal must be near it
  double gravity_angle_deg = 20.0;
  // Segments.
  int min_segment_points = 150;
  unsigned seed = 7;
  // The largest cloud segmented (points); a larger one is refused (opo segment) rather than
  // left to run for minutes: an unorganised cloud's cost grows faster than its size.
  int max_points = 1000000;

  Status validate() const;
};

Result<SegmentationConfig> load_segmentation_config(const std::string& path);
void read_config(const yaml::Reader& r, SegmentationConfig* c);
void write_config(ConfigWriter& w, const SegmentationConfig& c);

struct SegmentationResult {
  // One label per point: 0 invalid / unlabelled, 1 support plane, 2.. objects (largest first).
  std::vector<std::uint32_t> labels;
  int num_segments = 0;
  bool plane_found = false;
  Eigen::Vector4d plane = Eigen::Vector4d::Zero();  // n·x + d = 0, n towards the sensor side
};

// The whole segmentation: estimate_normals, fit_support_plane, segment_objects. An unorganised
// cloud seen from one sensor at the origin is put back on a pixel grid first.
SegmentationResult segment_cloud(const PointCloud& cloud, const SegmentationConfig& config);

// The stages, each replaceable (bench/dependencies_bench.cpp measures PCL's against them).
// Per-point normals (unit, facing the sensor at the origin; NaN where undefined).
std::vector<Eigen::Vector3f> estimate_normals(const PointCloud& cloud, const SegmentationConfig& config);

struct SupportPlane {
  bool found = false;
  Eigen::Vector4d plane = Eigen::Vector4d::Zero();  // n·x + d = 0, n towards the sensor side
  std::vector<char> inlier;                         // per point: on the plane, with a normal that agrees
  std::vector<char> excluded;                       // per point: on the plane or beyond it (not on an object)
};
// RANSAC on points with normals (gravity-aware when config.gravity_up is set), refined by total
// least squares on the inliers.
SupportPlane fit_support_plane(const PointCloud& cloud, const std::vector<Eigen::Vector3f>& normals,
                               const SegmentationConfig& config);
// Fills plane->inlier and plane->excluded for plane->plane (the classification fit_support_plane
// applies, for a plane found some other way).
void mark_support_plane(const PointCloud& cloud, const std::vector<Eigen::Vector3f>& normals,
                        const SegmentationConfig& config, SupportPlane* plane);
// Region growing over the points not excluded by the plane (stages 1 and 2).
SegmentationResult segment_objects(const PointCloud& cloud, const std::vector<Eigen::Vector3f>& normals,
                                   const SupportPlane& plane, const SegmentationConfig& config);

// Mean over ground-truth segments (labels >= min_gt_label) of the best-matching predicted
// segment's point IoU (predicted labels >= 2).
double mean_best_match_iou(const std::vector<std::uint32_t>& truth,
                           const std::vector<std::uint32_t>& predicted, std::uint32_t min_gt_label = 20);

}  // namespace opo
