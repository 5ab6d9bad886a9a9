#include "opo/planning/planner_config.h"

#include <sstream>
#include <vector>

#include "opo/core/io.h"
#include "opo/core/yaml.h"

namespace opo {
namespace {

struct EnumField {
  int* value;
  std::vector<std::string> names;
};

// Visits every field once, so parsing, emitting and the allowed-key list never drift apart.
template <typename V>
void visit_fields(PlannerConfig& c, V&& v) {
  v("num_states", c.num_states);
  v("initial_radius_scale", c.initial_radius_scale);
  v("orbit_radius_scale", c.orbit_radius_scale);
  v("min_clearance_m", c.min_clearance_m);
  v("max_loop_length_orbit_ratio", c.max_loop_length_orbit_ratio);
  v("loop_bound_slack_m", c.loop_bound_slack_m);
  v("sigma_loop_bound_m", c.sigma_loop_bound_m);
  v("completeness_mode", EnumField{reinterpret_cast<int*>(&c.completeness_mode), {"aspect_fit", "hinge"}});
  v("sigma_completeness_px", c.sigma_completeness_px);
  v("hinge_fill_ratio", c.hinge_fill_ratio);
  v("completeness_saturation_px", c.completeness_saturation_px);
  v("in_image_margin_px", c.in_image_margin_px);
  v("sigma_in_image_px", c.sigma_in_image_px);
  v("sigma_chassis_speed_mps", c.sigma_chassis_speed_mps);
  v("sigma_step_speed_mps", c.sigma_step_speed_mps);
  v("sigma_step_nonholonomic_mps", c.sigma_step_nonholonomic_mps);
  v("self_observation_margin_m", c.self_observation_margin_m);
  v("sigma_self_observation_m", c.sigma_self_observation_m);
  v("qc_chassis", c.qc_chassis);
  v("qc_arm", c.qc_arm);
  v("end_mode", EnumField{reinterpret_cast<int*>(&c.end_mode), {"pose", "pose_and_zero_velocity"}});
  v("sigma_end", c.sigma_end);
  v("start_at_rest", c.start_at_rest);
  v("joint_limit_margin_rad", c.joint_limit_margin_rad);
  v("sigma_joint_limit_rad", c.sigma_joint_limit_rad);
  v("sigma_speed", c.sigma_speed);
  v("sigma_nonholonomic_mps", c.sigma_nonholonomic_mps);
  v("obstacle_safety_m", c.obstacle_safety_m);
  v("object_safety_m", c.object_safety_m);
  v("sigma_obstacle_m", c.sigma_obstacle_m);
  v("map_resolution_m", c.map_resolution_m);
  v("floor_clearance_m", c.floor_clearance_m);
  v("floor_safety_m", c.floor_safety_m);
  v("min_camera_height_m", c.min_camera_height_m);
  v("sigma_floor_m", c.sigma_floor_m);
  v("camera_horizontal", c.camera_horizontal);
  v("sigma_camera_horizontal", c.sigma_camera_horizontal);
  v("max_iterations", c.max_iterations);
  v("repair_iterations", c.repair_iterations);
  v("function_tolerance", c.function_tolerance);
  v("jacobians", EnumField{reinterpret_cast<int*>(&c.jacobians), {"analytic", "numeric"}});
}

struct Parser {
  const yaml::Reader& r;
  void operator()(const char* key, double& f) const { f = r.get_double(key, f); }
  void operator()(const char* key, int& f) const { f = r.get_int(key, f); }
  void operator()(const char* key, bool& f) const { f = r.get_bool(key, f); }
  void operator()(const char* key, const EnumField& e) const {
    if (!r.has(key)) return;
    const std::string s = r.get_string(key);
    for (std::size_t i = 0; i < e.names.size(); ++i) {
      if (s == e.names[i]) {
        *e.value = static_cast<int>(i);
        return;
      }
    }
    std::string allowed;
    for (const auto& n : e.names) allowed += (allowed.empty() ? "" : "|") + n;
    r.child(key).fail("expected one of " + allowed + ", got '" + s + "'");
  }
};

struct Emitter {
  std::ostringstream& os;
  void operator()(const char* key, double f) const { os << key << ": " << format_double(f) << "\n"; }
  void operator()(const char* key, int f) const { os << key << ": " << f << "\n"; }
  void operator()(const char* key, bool f) const { os << key << ": " << (f ? "true" : "false") << "\n"; }
  void operator()(const char* key, const EnumField& e) const {
    os << key << ": " << e.names.at(static_cast<std::size_t>(*e.value)) << "\n";
  }
};

}  // namespace

Status PlannerConfig::validate() const {
  std::ostringstream os;
  if (num_states < 8) os << "num_states must be at least 8, got " << num_states;
  else if (num_states > 5000) os << "num_states must be at most 5000, got " << num_states;
  else if (!(initial_radius_scale > 0.1 && orbit_radius_scale > 0.1)) os << "radius scales must be > 0.1";
  else if (!(max_loop_length_orbit_ratio > 0.1)) os << "max_loop_length_orbit_ratio must be > 0.1";
  else if (!(loop_bound_slack_m >= 0 && sigma_loop_bound_m > 0)) os << "loop_bound_slack_m must be >= 0 and sigma_loop_bound_m > 0";
  else if (!(sigma_completeness_px > 0 && sigma_in_image_px > 0 && sigma_chassis_speed_mps > 0 &&
             in_image_margin_px >= 0 && sigma_self_observation_m > 0 && sigma_end > 0 &&
             sigma_joint_limit_rad > 0 && sigma_speed > 0 && sigma_nonholonomic_mps > 0 &&
             sigma_obstacle_m > 0 && sigma_floor_m > 0 && sigma_camera_horizontal > 0))
    os << "every sigma must be positive";
  else if (!(qc_chassis > 0 && qc_arm > 0)) os << "qc_chassis and qc_arm must be positive";
  else if (!(hinge_fill_ratio > 0 && hinge_fill_ratio <= 1)) os << "hinge_fill_ratio must be in (0, 1]";
  else if (!(completeness_saturation_px > 10)) os << "completeness_saturation_px must be > 10";
  else if (!(self_observation_margin_m >= 0 && obstacle_safety_m >= 0 && object_safety_m >= 0 &&
             floor_safety_m >= 0 && min_camera_height_m >= 0 && joint_limit_margin_rad >= 0 && min_clearance_m >= 0))
    os << "margins must be non-negative";
  else if (!(map_resolution_m >= 0.01 && map_resolution_m <= 1.0)) os << "map_resolution_m must be in [0.01, 1]";
  else if (!(sigma_step_speed_mps >= 0 && sigma_step_nonholonomic_mps >= 0))
    os << "sigma_step_speed_mps and sigma_step_nonholonomic_mps must be >= 0 (0 = off)";
  else if (max_iterations < 0) os << "max_iterations must be >= 0";
  else if (repair_iterations < 0) os << "repair_iterations must be >= 0";
  else if (!(function_tolerance > 0)) os << "function_tolerance must be positive";
  else return Status::ok();
  return Status::invalid_argument(os.str());
}

Result<PlannerConfig> parse_planner_config(const std::string& text, const std::string& source) {
  try {
    const yaml::Reader r = yaml::Reader::parse(text, source);
    PlannerConfig c;
    if (r.node().IsNull()) return c;  // empty file: defaults
    std::vector<std::string> keys;
    visit_fields(c, [&](const char* k, auto&&) { keys.emplace_back(k); });
    if (!r.node().IsMap()) r.fail("expected a mapping of planner settings");
    for (const auto& kv : r.node()) {
      const std::string key = kv.first.as<std::string>();
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
        yaml::Reader(kv.first, source, key).fail("unknown planner setting '" + key + "'");
      }
    }
    visit_fields(c, Parser{r});
    if (Status s = c.validate(); !s) return Status::invalid_argument(source + ": " + s.message());
    return c;
  } catch (const yaml::ConfigError& e) {
    return Status::parse_error(e.what());
  }
}

Result<PlannerConfig> load_planner_config(const std::string& path) {
  auto text = read_text_file(path);
  if (!text) return Status(text.status().code(), "planner config: " + text.status().message());
  return parse_planner_config(*text, path);
}

std::string planner_config_to_yaml(const PlannerConfig& c) {
  std::ostringstream os;
  PlannerConfig copy = c;
  visit_fields(copy, Emitter{os});
  return os.str();
}

}  // namespace opo
