// TrackerConfig's fields as a YAML section (the `tracking` section of a config file).
#include "opo/core/config_fields.h"
#include "opo/tracking/tracker.h"

namespace opo {
namespace {

using namespace config;  // the ranges


template <class C, class V>
void visit_tracker(C& c, V& v) {
  v("min_range_m", c.min_range_m, non_negative());
  v("max_range_m", c.max_range_m, positive());
  v.require(c.max_range_m > c.min_range_m, "max_range_m", "must exceed min_range_m");
  v("pixel_stride", c.pixel_stride, at_least(1));
  v("model_voxel_m", c.model_voxel_m, in(0.002, 0.5));
  v("fusion_stride", c.fusion_stride, at_least(1));
  v("normal_baseline_px", c.normal_baseline_px, at_least(1));
  v("reference_downsample", c.reference_downsample, at_least(1));
  v("reference_margin", c.reference_margin, in(0.0, 1.0));
  v("gate_m", c.gate_m, positive());
  v("level_stride", c.level_stride, at_least(1));
  v("level_search_radius", c.level_search_radius, non_negative());
  v.require(!c.gate_m.empty(), "gate_m", "needs at least one level");
  v.require(c.level_stride.size() == c.gate_m.size(), "level_stride", "needs one entry per gate_m level");
  v.require(c.level_search_radius.size() == c.gate_m.size(), "level_search_radius", "needs one entry per gate_m level");
  v("iterations_per_level", c.iterations_per_level, at_least(1));
  v("convergence", c.convergence, positive());
  v("noise_floor_m", c.noise_floor_m, positive());
  v("noise_coeff_per_m", c.noise_coeff_per_m, non_negative());
  v("photometric_weight", c.photometric_weight, non_negative());
  v("photometric_sigma", c.photometric_sigma, positive());
  v("photometric_min_gradient", c.photometric_min_gradient, non_negative());
  v("photometric_points", c.photometric_points, at_least(1));
  v("photometric_from_level", c.photometric_from_level, non_negative());
  v("photometric_blur_px", c.photometric_blur_px, non_negative());
  v("photometric_depth_tolerance_m", c.photometric_depth_tolerance_m, non_negative());
  v("min_valid_points", c.min_valid_points, at_least(1));
  v("min_inlier_fraction", c.min_inlier_fraction, in(0.0, 1.0));
  v("max_free_space_violation", c.max_free_space_violation, in(0.0, 1.0));
  v("max_jump_m", c.max_jump_m, positive());
  v("max_jump_deg", c.max_jump_deg, positive());
  v("min_hessian_eigen", c.min_hessian_eigen, non_negative());
  v("degenerate_eigen_with_prior", c.degenerate_eigen_with_prior, non_negative());
  v("prior_sigma_m", c.prior_sigma_m, positive());
  v("prior_sigma_rad", c.prior_sigma_rad, positive());
  v("prior_effective_points", c.prior_effective_points, non_negative());
  v("planar_correction", c.planar_correction);
  v("manhattan_sigma_rad", c.manhattan_sigma_rad, non_negative());
  v("manhattan_gate_rad", c.manhattan_gate_rad, positive());
  v("manhattan_max_tilt_rad", c.manhattan_max_tilt_rad, in(0.0, 1.5));
  v("manhattan_min_normals", c.manhattan_min_normals, at_least(1));
  v("manhattan_walls_only", c.manhattan_walls_only);
  v("manhattan_process_sigma_rad", c.manhattan_process_sigma_rad, non_negative());
  v("manhattan_floor_sigma_rad", c.manhattan_floor_sigma_rad, positive());
  v("manhattan_info_inflation", c.manhattan_info_inflation, positive());
  v("wall_position", c.wall_position);
  v.require(!c.wall_position || (c.manhattan_sigma_rad > 0 && c.manhattan_walls_only && c.manhattan_process_sigma_rad > 0),
            "wall_position", "needs the Kalman-weighted walls-only structural yaw (manhattan_sigma_rad > 0, "
            "manhattan_walls_only: true, manhattan_process_sigma_rad > 0)");
  v("wall_position_process_floor_m", c.wall_position_process_floor_m, non_negative());
  v("wall_position_floor_sigma_m", c.wall_position_floor_sigma_m, positive());
  v("wall_position_range_m", c.wall_position_range_m, positive());
  v("wall_position_gate_m", c.wall_position_gate_m, positive());
  v("max_surfel_weight", c.max_surfel_weight, at_least(1));
  v("mature_guard_m", c.mature_guard_m, non_negative());
}

}  // namespace

OPO_CONFIG_IO(TrackerConfig, visit_tracker)

}  // namespace opo
