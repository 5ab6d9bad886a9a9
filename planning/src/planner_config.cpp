#include "opo/planning/planner_config.h"

#include <sstream>
#include <vector>

#include "opo/core/io.h"
#include "opo/core/config_fields.h"
#include "opo/core/geometry.h"

namespace opo {
namespace {

template <class C, class V>
void visit_planner(C& c, V& v) {
  using namespace config;
  v("num_states", c.num_states, in(8, 5000));
  v("initial_radius_scale", c.initial_radius_scale, greater_than(0.1));
  v("orbit_radius_scale", c.orbit_radius_scale, greater_than(0.1));
  v("min_clearance_m", c.min_clearance_m, non_negative());
  v("loop_bound_slack_m", c.loop_bound_slack_m, non_negative());
  v("sigma_loop_bound_m", c.sigma_loop_bound_m, positive());
  v("observation_arc", c.observation_arc);
  v("coverage_incidence_deg", c.coverage_incidence_deg, Range{0.0, 90.0, true, true});
  v("coverage_slack_deg", c.coverage_slack_deg, in(0.0, 90.0));
  v("arc_margin_deg", c.arc_margin_deg, in(0.0, 360.0));
  v("entry_shift_max_deg", c.entry_shift_max_deg, in(0.0, 180.0));
  v.choice("completeness_mode", c.completeness_mode, {"aspect_fit", "hinge"});
  v("sigma_completeness_px", c.sigma_completeness_px, positive());
  v("hinge_fill_ratio", c.hinge_fill_ratio, Range{0.0, 1.0, true, false});
  v("completeness_saturation_px", c.completeness_saturation_px, greater_than(10));
  v("in_image_margin_px", c.in_image_margin_px, non_negative());
  v("sigma_in_image_px", c.sigma_in_image_px, positive());
  v("sigma_chassis_speed_mps", c.sigma_chassis_speed_mps, positive());
  v("sigma_step_speed_mps", c.sigma_step_speed_mps, non_negative());
  v("sigma_step_nonholonomic_mps", c.sigma_step_nonholonomic_mps, non_negative());
  v("sigma_step_limit_radps", c.sigma_step_limit_radps, non_negative());
  v("max_state_step_rad", c.max_state_step_rad, Range{0.0, kPi, true, false});
  v("self_observation_margin_m", c.self_observation_margin_m, non_negative());
  v("sigma_self_observation_m", c.sigma_self_observation_m, positive());
  v("qc_chassis", c.qc_chassis, positive());
  v("qc_arm", c.qc_arm, positive());
  v.choice("end_mode", c.end_mode, {"pose", "pose_and_zero_velocity"});
  v("sigma_end", c.sigma_end, positive());
  v("start_at_rest", c.start_at_rest);
  v("joint_limit_margin_rad", c.joint_limit_margin_rad, non_negative());
  v("sigma_joint_limit_rad", c.sigma_joint_limit_rad, positive());
  v("sigma_speed", c.sigma_speed, positive());
  v("sigma_camera_time", c.sigma_camera_time, non_negative());
  v("sigma_nonholonomic_mps", c.sigma_nonholonomic_mps, positive());
  v("obstacle_safety_m", c.obstacle_safety_m, non_negative());
  v("object_safety_m", c.object_safety_m, non_negative());
  v("sigma_obstacle_m", c.sigma_obstacle_m, positive());
  v("map_resolution_m", c.map_resolution_m, in(0.01, 1.0));
  v("floor_clearance_m", c.floor_clearance_m, non_negative());
  v("floor_safety_m", c.floor_safety_m, non_negative());
  v("min_camera_height_m", c.min_camera_height_m, non_negative());
  v("sigma_floor_m", c.sigma_floor_m, positive());
  v("camera_horizontal", c.camera_horizontal);
  v("sigma_camera_horizontal", c.sigma_camera_horizontal, positive());
  v("max_iterations", c.max_iterations, non_negative());
  v("repair_iterations", c.repair_iterations, non_negative());
  v("complete_view_rate", c.complete_view_rate, Range{0.0, 1.0, true, false});
  v("blocked_view_completeness_weight", c.blocked_view_completeness_weight, Range{0.0, 1.0, false, false});
  v("function_tolerance", c.function_tolerance, positive());
  v.choice("jacobians", c.jacobians, {"analytic", "numeric"});
}

}  // namespace

OPO_CONFIG_IO(PlannerConfig, visit_planner)

Result<PlannerConfig> parse_planner_config(const std::string& text, const std::string& source) {
  PlannerConfig c;
  try {
    const yaml::Reader r = yaml::Reader::parse(text, source);
    // A config file of the common schema (slam, planner, active, sim): its planner section.
    if (r.has("planner")) {
      r.expect_map({"slam", "planner", "active", "sim"});
      read_config(r.child("planner"), &c);
    } else {
      read_config(r, &c);
    }
  } catch (const yaml::ConfigError& e) {
    return Status::parse_error(e.what());
  }
  if (Status s = c.validate(); !s) return Status::invalid_argument(source + ": " + s.message());
  return c;
}

Result<PlannerConfig> load_planner_config(const std::string& path) {
  auto text = read_text_file(path);
  if (!text) return Status(text.status().code(), "planner config: " + text.status().message());
  return parse_planner_config(*text, path);
}

std::string planner_config_to_yaml(const PlannerConfig& c) { return config_to_yaml(c); }

}  // namespace opo
