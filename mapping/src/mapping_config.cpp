// The mapping configs as YAML sections (`octomap` and `objects` of a config file).
#include "opo/core/config_fields.h"
#include "opo/mapping/object_map.h"
#include "opo/mapping/occupancy_map.h"

namespace opo {
namespace {

using namespace config;  // the ranges


template <class C, class V>
void visit_octomap(C& c, V& v) {
  v("resolution_m", c.resolution_m, in(0.01, 1.0));
  v("max_range_m", c.max_range_m, config::greater_than(0.1));
  v("discretize", c.discretize);
  v("pixel_stride", c.pixel_stride, at_least(1));
  v("fuse_colour", c.fuse_colour);
}

template <class C, class V>
void visit_objects(C& c, V& v) {
  v("voxel_m", c.voxel_m, positive());
  v("association_distance_m", c.association_distance_m, non_negative());
  v("min_cluster_points", c.min_cluster_points, at_least(1));
  v("min_object_height_m", c.min_object_height_m, non_negative());
  v("min_observations", c.min_observations, at_least(1));
  v("min_detection_score", c.min_detection_score, in(0.0, 1.0));
  v("detections_only", c.detections_only);
  v("cluster_gap_m", c.cluster_gap_m, non_negative());
  v("box_percentile", c.box_percentile, in(0.0, 0.49));
  v("min_normal_support", c.min_normal_support, non_negative());
  v("sdf_voxel_m", c.sdf_voxel_m, positive());
  v("sdf_truncation_m", c.sdf_truncation_m, positive());
  v("sdf_voxels_across", c.sdf_voxels_across, non_negative());
  v("sdf_min_voxel_m", c.sdf_min_voxel_m, positive());
  v("sdf_depth_noise_per_m", c.sdf_depth_noise_per_m, non_negative());
  v("sdf_margin_m", c.sdf_margin_m, non_negative());
  v("min_surface_points", c.min_surface_points, at_least(1));
  v("crop_pixel_stride", c.crop_pixel_stride, at_least(1));
  v("segmentation", c.segmentation);
}

}  // namespace

OPO_CONFIG_IO(OccupancyMapConfig, visit_octomap)
OPO_CONFIG_IO(ObjectMapConfig, visit_objects)

}  // namespace opo
