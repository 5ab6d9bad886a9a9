// A corpus of bad inputs, one table row each, across the commands: bad flags, strict config,
// robot, scene and generator files, corrupt data files, outputs that cannot be written. Each
// row runs the command in-process and asserts its exit code (2: usage or configuration, 1:
// processing), that the one-line message names the file or flag at fault, that no internal error
// reaches the user, and that the output folder (holding an earlier run) is left as it was.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "opo/apps/cli.h"
#include "opo/core/io.h"

namespace opo {
namespace {

namespace fs = std::filesystem;

// Inputs are written into the case's folder: "{f}" in the arguments is the file (with the
// row's file name and content), "{out}" an output folder holding an earlier run, "{dir}" the
// case's folder itself (for dataset layouts of several files).
struct BadInput {
  std::string name;
  std::vector<std::string> args;
  int code;
  std::string names;  // what the message must name: a flag, a file name, a key
  std::string file_name = "";
  std::string file_content = "";
  std::vector<std::pair<std::string, std::string>> more_files = {};  // name, content under {dir}
};

void PrintTo(const BadInput& b, std::ostream* os) { *os << b.name; }

std::string bundled(const std::string& rel) {
  auto text = read_text_file(std::string(OPO_SOURCE_DIR) + "/" + rel);
  return text.is_ok() ? *text : std::string();
}

// `text` with the first occurrence of `from` replaced (empty when absent: the row then fails
// loudly, as the bundled file it mutates has changed).
std::string mutate(const std::string& text, const std::string& from, const std::string& to) {
  const auto i = text.find(from);
  if (i == std::string::npos) return "";
  return text.substr(0, i) + to + text.substr(i + from.size());
}

const std::string kRobot = bundled("robot/config/wam_diffdrive.yaml");
const std::string kRobotPath = std::string(OPO_SOURCE_DIR) + "/robot/config/wam_diffdrive.yaml";
const std::string kMesh = std::string(OPO_DATASETS_DIR) + "/meshes/aws_NightStand_01/aws_NightStand_01_visual.DAE";
const std::string kScene = "name: small\nroom: {min: [-3.5, -3.5], max: [3.5, 3.5], wall_height_m: 2.5}\nobjects:\n"
                           "  - {id: stand, label: nightstand, mesh: " + kMesh +
                           ", xyz: [0.0, 0.0, 0.0], yaw_rad: 0.4}\nrobot: {config: " + kRobotPath +
                           ", start: [-2.6, -0.8, 0.0], joints: [1.5707963, 0, 0, 0.3, 0, 0, 0]}\n";
const std::string kPcdHeader = "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";
const std::string kObject = "0 0 0.5 0 1 1 1";
const std::string kTum = std::string(OPO_DATASETS_DIR) + "/tum_fr3_cabinet";

std::vector<BadInput> cases() {
  std::vector<BadInput> c;
  auto add = [&](BadInput b) { c.push_back(std::move(b)); };
  // ---- flags
  add({"plan_object_count", {"plan", "--object", "0 0 0.5 0 1 1", "--out", "{out}"}, 2, "--object"});
  add({"plan_object_nan", {"plan", "--object", "0 nan 0.5 0 1 1 1", "--out", "{out}"}, 2, "--object"});
  add({"plan_object_inf", {"plan", "--object", "0 0 inf 0 1 1 1", "--out", "{out}"}, 2, "--object"});
  add({"plan_object_negative_extent", {"plan", "--object", "0 0 0.5 0 -1 1 1", "--out", "{out}"}, 2, "--object"});
  add({"plan_object_word", {"plan", "--object", "0 0 0.5 zero 1 1 1", "--out", "{out}"}, 2, "--object"});
  add({"plan_start_nan", {"plan", "--object", kObject, "--start", "nan 0 0", "--out", "{out}"}, 2, "--start"});
  add({"plan_start_count", {"plan", "--object", kObject, "--start", "1 2", "--out", "{out}"}, 2, "--start"});
  add({"plan_start_inside", {"plan", "--object", kObject, "--start", "0.1 0 0", "--out", "{out}"}, 1, "overlaps the object"});
  add({"plan_joints_count", {"plan", "--object", kObject, "--start-joints", "0 0 0", "--out", "{out}"}, 2, "--start-joints"});
  add({"plan_joints_limit", {"plan", "--object", kObject, "--start-joints", "9 0 0 0 0 0 0", "--out", "{out}"}, 2, "joint"});
  add({"plan_states_low", {"plan", "--object", kObject, "--states", "3", "--out", "{out}"}, 2, "--states"});
  add({"plan_states_word", {"plan", "--object", kObject, "--states", "many", "--out", "{out}"}, 2, "--states"});
  add({"plan_method", {"plan", "--object", kObject, "--method", "spiral", "--out", "{out}"}, 2, "--method"});
  add({"plan_jacobians", {"plan", "--object", kObject, "--jacobians", "magic", "--out", "{out}"}, 2, "--jacobians"});
  add({"plan_no_object", {"plan", "--out", "{out}"}, 2, "--object"});
  add({"plan_object_and_objects", {"plan", "--object", kObject, "--objects", "{f}", "--object-id", "0", "--out", "{out}"}, 2,
       "--object", "objects.json", "{}"});
  add({"plan_unknown_flag", {"plan", "--object", kObject, "--speed", "2", "--out", "{out}"}, 2, "--speed"});
  add({"sim_seed_negative", {"sim", "--scene", "bedroom", "--seed", "-1", "--out", "{out}"}, 2, "--seed"});
  add({"sim_seed_fraction", {"sim", "--scene", "bedroom", "--seed", "1.5", "--out", "{out}"}, 2, "--seed"});
  add({"sim_frame_rate_high", {"sim", "--scene", "bedroom", "--frame-rate", "100", "--out", "{out}"}, 2, "--frame-rate"});
  add({"sim_frame_rate_nan", {"sim", "--scene", "bedroom", "--frame-rate", "nan", "--out", "{out}"}, 2, "--frame-rate"});
  add({"sim_method", {"sim", "--scene", "bedroom", "--method", "random", "--out", "{out}"}, 2, "--method"});
  add({"sim_fidelity", {"sim", "--scene", "bedroom", "--fidelity", "draft", "--out", "{out}"}, 2, "--fidelity"});
  add({"sim_scene_unknown", {"sim", "--scene", "kitchen", "--out", "{out}"}, 2, "kitchen"});
  add({"sim_scene_generated_word", {"sim", "--scene", "generated:x", "--out", "{out}"}, 2, "generated:x"});
  add({"map_resolution_high", {"map", "--dataset", kTum, "--resolution", "5", "--out", "{out}"}, 2, "--resolution"});
  add({"map_resolution_nan", {"map", "--dataset", kTum, "--resolution", "nan", "--out", "{out}"}, 2, "--resolution"});
  add({"map_pixel_stride_zero", {"map", "--dataset", kTum, "--pixel-stride", "0", "--out", "{out}"}, 2, "--pixel-stride"});
  add({"map_depth_scale_negative", {"map", "--dataset", kTum, "--depth-scale", "-3", "--out", "{out}"}, 2, "--depth-scale"});
  add({"map_depth_scale_huge", {"map", "--dataset", kTum, "--depth-scale", "1e400", "--out", "{out}"}, 2, "--depth-scale"});
  add({"map_intrinsics_count", {"map", "--dataset", kTum, "--intrinsics", "525 525 320", "--out", "{out}"}, 2, "--intrinsics"});
  add({"map_intrinsics_zero", {"map", "--dataset", kTum, "--intrinsics", "0 525 320 240", "--out", "{out}"}, 2, "--intrinsics"});
  add({"map_dataset_missing", {"map", "--dataset", "/nonexistent/recording", "--out", "{out}"}, 2, "/nonexistent/recording"});
  add({"eval_seeds_word", {"eval", "--scenes", "bedroom", "--seeds", "a", "--out", "{out}"}, 2, "--seeds"});
  add({"eval_seeds_range", {"eval", "--scenes", "bedroom", "--seeds", "5-2", "--out", "{out}"}, 2, "--seeds"});
  add({"eval_jobs_zero", {"eval", "--scenes", "bedroom", "--jobs", "0", "--out", "{out}"}, 2, "--jobs"});
  add({"eval_shard", {"eval", "--scenes", "bedroom", "--shard", "3/2", "--out", "{out}"}, 2, "--shard"});
  add({"eval_methods", {"eval", "--scenes", "bedroom", "--methods", "opo,spiral", "--out", "{out}"}, 2, "--methods"});
  add({"eval_scene_unknown", {"eval", "--scenes", "bedroom,kitchen", "--out", "{out}"}, 2, "kitchen"});
  add({"scene_generate_seed", {"scene", "generate", "--seed", "-2", "--out", "{dir}/scene.yaml"}, 2, "--seed"});
  add({"segment_cloud_missing", {"segment", "--cloud", "/nonexistent.pcd", "--out", "{dir}/labels.pcd"}, 2, "/nonexistent.pcd"});
  add({"log_level", {"--log-level", "loud", "plan", "--object", kObject, "--out", "{out}"}, 2, "--log-level"});

  // ---- config files (--config): duplicate keys, NaN and inf, ranges, signs, types, unknown keys
  const std::string planner = "planner:\n  sigma_obstacle_m: 0.005\n  num_states: 240\n";
  add({"plan_config_duplicate", {"plan", "--object", kObject, "--config", "{f}", "--out", "{out}"}, 2, "planner.yaml:3",
       "planner.yaml", "planner:\n  num_states: 240\n  num_states: 120\n"});
  add({"plan_config_nan", {"plan", "--object", kObject, "--config", "{f}", "--out", "{out}"}, 2, "sigma_obstacle_m",
       "planner.yaml", mutate(planner, "0.005", ".nan")});
  add({"plan_config_inf", {"plan", "--object", kObject, "--config", "{f}", "--out", "{out}"}, 2, "sigma_obstacle_m",
       "planner.yaml", mutate(planner, "0.005", ".inf")});
  add({"plan_config_negative_sigma", {"plan", "--object", kObject, "--config", "{f}", "--out", "{out}"}, 2,
       "sigma_obstacle_m", "planner.yaml", mutate(planner, "0.005", "-0.005")});
  add({"plan_config_states_range", {"plan", "--object", kObject, "--config", "{f}", "--out", "{out}"}, 2, "num_states",
       "planner.yaml", mutate(planner, "240", "2")});
  add({"plan_config_states_fraction", {"plan", "--object", kObject, "--config", "{f}", "--out", "{out}"}, 2,
       "num_states", "planner.yaml", mutate(planner, "240", "240.5")});
  add({"plan_config_word", {"plan", "--object", kObject, "--config", "{f}", "--out", "{out}"}, 2, "sigma_obstacle_m",
       "planner.yaml", mutate(planner, "0.005", "small")});
  add({"plan_config_unknown_key", {"plan", "--object", kObject, "--config", "{f}", "--out", "{out}"}, 2, "sigma_obstcle_m",
       "planner.yaml", mutate(planner, "sigma_obstacle_m", "sigma_obstcle_m")});
  add({"plan_config_not_yaml", {"plan", "--object", kObject, "--config", "{f}", "--out", "{out}"}, 2, "planner.yaml",
       "planner.yaml", "planner: [unclosed\n"});
  add({"plan_config_list", {"plan", "--object", kObject, "--config", "{f}", "--out", "{out}"}, 2, "planner.yaml",
       "planner.yaml", "- 1\n- 2\n"});
  add({"plan_config_missing", {"plan", "--object", kObject, "--config", "/nonexistent/planner.yaml", "--out", "{out}"}, 2,
       "/nonexistent/planner.yaml"});
  add({"plan_config_bool", {"plan", "--object", kObject, "--config", "{f}", "--out", "{out}"}, 2, "observation_arc",
       "planner.yaml", "planner:\n  observation_arc: maybe\n"});
  add({"plan_config_complete_rate", {"plan", "--object", kObject, "--config", "{f}", "--out", "{out}"}, 2,
       "complete_view_rate", "planner.yaml", "planner:\n  complete_view_rate: 1.5\n"});
  add({"plan_config_safety_negative", {"plan", "--object", kObject, "--config", "{f}", "--out", "{out}"}, 2,
       "obstacle_safety_m", "planner.yaml", "planner:\n  obstacle_safety_m: -0.1\n"});
  const std::string sim = "slam:\n  octomap:\n    resolution_m: 0.05\nactive:\n  max_targets: 6\nsim:\n  physics: true\n";
  add({"sim_config_duplicate_section", {"sim", "--scene", "bedroom", "--config", "{f}", "--out", "{out}"}, 2, "sim.yaml",
       "sim.yaml", sim + "active:\n  max_targets: 3\n"});
  add({"sim_config_resolution_nan", {"sim", "--scene", "bedroom", "--config", "{f}", "--out", "{out}"}, 2, "resolution_m",
       "sim.yaml", mutate(sim, "0.05", ".nan")});
  add({"sim_config_resolution_negative", {"sim", "--scene", "bedroom", "--config", "{f}", "--out", "{out}"}, 2,
       "resolution_m", "sim.yaml", mutate(sim, "0.05", "-0.05")});
  add({"sim_config_targets_negative", {"sim", "--scene", "bedroom", "--config", "{f}", "--out", "{out}"}, 2,
       "max_targets", "sim.yaml", mutate(sim, "6", "-6")});
  add({"sim_config_unknown_section", {"sim", "--scene", "bedroom", "--config", "{f}", "--out", "{out}"}, 2, "simulation",
       "sim.yaml", mutate(sim, "sim:", "simulation:")});
  add({"sim_config_physics_word", {"sim", "--scene", "bedroom", "--config", "{f}", "--out", "{out}"}, 2, "physics",
       "sim.yaml", mutate(sim, "true", "sometimes")});
  add({"sim_config_method", {"sim", "--scene", "bedroom", "--config", "{f}", "--out", "{out}"}, 2, "method",
       "sim.yaml", "active:\n  method: spiral\n"});
  add({"sim_config_replans_range", {"sim", "--scene", "bedroom", "--config", "{f}", "--out", "{out}"}, 2,
       "max_replans_per_target", "sim.yaml", "active:\n  max_replans_per_target: 1000\n"});
  add({"sim_config_min_observations", {"sim", "--scene", "bedroom", "--config", "{f}", "--out", "{out}"}, 2,
       "min_observations", "sim.yaml", "slam:\n  objects:\n    min_observations: -2\n"});
  add({"sim_config_depth_range", {"sim", "--scene", "bedroom", "--config", "{f}", "--out", "{out}"}, 2, "sim.yaml",
       "sim.yaml", "slam:\n  min_depth_m: 9.0\n  max_depth_m: 8.0\n"});
  add({"sim_config_empty_value", {"sim", "--scene", "bedroom", "--config", "{f}", "--out", "{out}"}, 2, "max_targets",
       "sim.yaml", "active:\n  max_targets:\n"});
  add({"sim_config_tab", {"sim", "--scene", "bedroom", "--config", "{f}", "--out", "{out}"}, 2, "sim.yaml", "sim.yaml",
       "active:\n\tmax_targets: 6\n"});
  const std::string slam = "slam:\n  octomap:\n    resolution_m: 0.05\n  objects:\n    min_observations: 3\n";
  add({"map_config_duplicate", {"map", "--dataset", kTum, "--config", "{f}", "--out", "{out}"}, 2, "map.yaml:6",
       "map.yaml", slam + "  objects:\n    min_observations: 4\n"});
  add({"map_config_min_observations", {"map", "--dataset", kTum, "--config", "{f}", "--out", "{out}"}, 2,
       "min_observations", "map.yaml", mutate(slam, "3", "-3")});
  add({"map_config_resolution_inf", {"map", "--dataset", kTum, "--config", "{f}", "--out", "{out}"}, 2, "resolution_m",
       "map.yaml", mutate(slam, "0.05", ".inf")});
  add({"map_config_range_negative", {"map", "--dataset", kTum, "--config", "{f}", "--out", "{out}"}, 2, "max_range_m",
       "map.yaml", "slam:\n  octomap:\n    max_range_m: -5\n"});
  add({"map_config_gate", {"map", "--dataset", kTum, "--config", "{f}", "--out", "{out}"}, 2, "gate_m", "map.yaml",
       "slam:\n  tracking:\n    gate_m: [0.3, -0.15, 0.07, 0.035]\n"});
  add({"eval_config_nan", {"eval", "--scenes", "bedroom", "--config", "{f}", "--out", "{out}"}, 2, "resolution_m",
       "sim.yaml", mutate(sim, "0.05", ".nan")});
  add({"eval_config_duplicate", {"eval", "--scenes", "bedroom", "--config", "{f}", "--out", "{out}"}, 2, "sim.yaml",
       "sim.yaml", sim + "sim:\n  physics: false\n"});
  add({"eval_config_unknown", {"eval", "--scenes", "bedroom", "--config", "{f}", "--out", "{out}"}, 2, "tracker",
       "sim.yaml", "slam:\n  tracker:\n    gate_m: [0.3]\n"});
  const std::string seg = "neighbor_radius_m: 0.02\nplane_iterations: 200\n";
  add({"segment_config_iterations", {"segment", "--cloud", std::string(OPO_DATASETS_DIR) + "/mosd/test1.pcd", "--config", "{f}",
                                     "--out", "{dir}/labels.pcd"}, 2, "plane_iterations", "seg.yaml",
       mutate(seg, "200", "1000000000")});
  add({"segment_config_negative", {"segment", "--cloud", std::string(OPO_DATASETS_DIR) + "/mosd/test1.pcd", "--config",
                                   "{f}", "--out", "{dir}/labels.pcd"}, 2, "neighbor_radius_m", "seg.yaml",
       mutate(seg, "0.02", "-0.02")});
  add({"segment_config_duplicate", {"segment", "--cloud", std::string(OPO_DATASETS_DIR) + "/mosd/test1.pcd", "--config",
                                    "{f}", "--out", "{dir}/labels.pcd"}, 2, "seg.yaml:3", "seg.yaml",
       seg + "plane_iterations: 300\n"});
  const std::string gen = "min_side_m: 5.0\nmax_side_m: 9.0\nmin_clusters: 2\nmax_clusters: 4\n";
  add({"generator_side_range", {"scene", "generate", "--seed", "1", "--config", "{f}", "--out", "{dir}/scene.yaml"}, 2,
       "min_side_m", "gen.yaml", mutate(gen, "5.0", "1.0")});
  add({"generator_nan", {"scene", "generate", "--seed", "1", "--config", "{f}", "--out", "{dir}/scene.yaml"}, 2,
       "max_side_m", "gen.yaml", mutate(gen, "9.0", ".nan")});
  add({"generator_duplicate", {"scene", "generate", "--seed", "1", "--config", "{f}", "--out", "{dir}/scene.yaml"}, 2,
       "gen.yaml:5", "gen.yaml", gen + "min_clusters: 3\n"});
  add({"generator_clusters_order", {"scene", "generate", "--seed", "1", "--config", "{f}", "--out", "{dir}/scene.yaml"},
       2, "clusters", "gen.yaml", "min_clusters: 5\nmax_clusters: 2\n"});

  // ---- robot files (--robot)
  auto robot_case = [&](const std::string& name, const std::string& from, const std::string& to, const std::string& names) {
    add({"robot_" + name, {"plan", "--robot", "{f}", "--object", kObject, "--out", "{out}"}, 2, names, "robot.yaml",
         mutate(kRobot, from, to)});
  };
  robot_case("footprint_negative", "footprint_radius_m: 0.3", "footprint_radius_m: -0.3", "footprint_radius_m");
  robot_case("speed_nan", "max_linear_speed_mps: 0.5", "max_linear_speed_mps: .nan", "max_linear_speed_mps");
  robot_case("speed_zero", "max_angular_speed_radps: 1.0", "max_angular_speed_radps: 0", "max_angular_speed_radps");
  robot_case("duplicate_key", "  footprint_radius_m: 0.3\n", "  footprint_radius_m: 0.3\n  footprint_radius_m: 0.4\n",
             "robot.yaml:10");
  robot_case("dh_rows", "    - {a: 0.0,    alpha: 0.0,                 d: 0.06,  theta_offset: 0.0}\n", "", "dh");
  robot_case("dh_inf", "d: 0.345", "d: .inf", "robot.yaml");
  robot_case("limits_reversed", "- [-2.6, 2.6]", "- [2.6, -2.6]", "joint_limits_rad");
  robot_case("sphere_radius", "radius: 0.15}", "radius: -0.15}", "radius");
  robot_case("sphere_frame", "{frame: 1, center: [0, 0, 0], radius: 0.15}", "{frame: 9, center: [0, 0, 0], radius: 0.15}",
             "frame");
  robot_case("intrinsics_zero", "fx: 554.254691191187,", "fx: 0,", "fx");
  robot_case("width_fraction", "width: 640", "width: 640.5", "width");
  robot_case("chassis_type", "type: diff_drive", "type: hovercraft", "type");
  robot_case("rotation_not_orthonormal", "rotation: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]",
             "rotation: [[0, 0, 2], [-1, 0, 0], [0, -1, 0]]", "rotation");
  robot_case("joint_speed_count", "max_joint_speed_radps: [2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0]",
             "max_joint_speed_radps: [2.0, 2.0]", "max_joint_speed_radps");
  add({"fk_robot_missing", {"fk", "--robot", "/nonexistent/robot.yaml"}, 2, "/nonexistent/robot.yaml"});
  add({"fk_robot_empty", {"fk", "--robot", "{f}"}, 2, "robot.yaml", "robot.yaml", ""});

  // ---- scene files (sim --scene FILE)
  auto scene_case = [&](const std::string& name, const std::string& from, const std::string& to, const std::string& names) {
    add({"scene_" + name, {"sim", "--scene", "{f}", "--out", "{out}"}, 2, names, "scene.yaml", mutate(kScene, from, to)});
  };
  scene_case("wall_height_negative", "wall_height_m: 2.5", "wall_height_m: -2.5", "wall_height_m");
  scene_case("room_inverted", "{min: [-3.5, -3.5], max: [3.5, 3.5]", "{min: [3.5, 3.5], max: [-3.5, -3.5]", "room");
  scene_case("xyz_nan", "xyz: [0.0, 0.0, 0.0]", "xyz: [.nan, 0.0, 0.0]", "xyz");
  scene_case("xyz_count", "xyz: [0.0, 0.0, 0.0]", "xyz: [0.0, 0.0]", "xyz");
  scene_case("mesh_missing", kMesh, "/nonexistent/mesh.dae", "/nonexistent/mesh.dae");
  scene_case("duplicate_key", "name: small\n", "name: small\nname: other\n", "scene.yaml:2");
  scene_case("objects_not_list", "objects:\n  - {id", "objects: {a: 1}\nunused:\n  - {id", "objects");
  scene_case("start_in_object", "start: [-2.6, -0.8, 0.0]", "start: [0.0, 0.0, 0.0]", "start");
  scene_case("start_outside", "start: [-2.6, -0.8, 0.0]", "start: [-9.0, -0.8, 0.0]", "start");
  scene_case("joints_count", "joints: [1.5707963, 0, 0, 0.3, 0, 0, 0]", "joints: [1.5707963, 0]", "joints");
  scene_case("robot_missing", kRobotPath, "/nonexistent/robot.yaml", "/nonexistent/robot.yaml");
  scene_case("unknown_key", "yaw_rad: 0.4", "yaw_deg: 0.4", "yaw_deg");

  // ---- data files
  add({"plan_map_corrupt", {"plan", "--object", kObject, "--map", "{f}", "--out", "{out}"}, 2, "map.bt", "map.bt",
       "# Octomap OcTree binary file\nid OcTree\nsize 12\nres 0.05\ndata\n\x01\x02"});
  add({"plan_map_text", {"plan", "--object", kObject, "--map", "{f}", "--out", "{out}"}, 2, "map.bt", "map.bt",
       "not an octomap\n"});
  add({"plan_map_missing", {"plan", "--object", kObject, "--map", "/nonexistent/map.bt", "--out", "{out}"}, 2,
       "/nonexistent/map.bt"});
  add({"plan_objects_not_json", {"plan", "--objects", "{f}", "--object-id", "0", "--out", "{out}"}, 2, "objects.json",
       "objects.json", "{\"objects\": [\n"});
  add({"plan_objects_unknown_id", {"plan", "--objects", "{f}", "--object-id", "7", "--out", "{out}"}, 2, "7",
       "objects.json", "{\"objects\": []}\n"});
  add({"plan_objects_nan_box", {"plan", "--objects", "{f}", "--object-id", "0", "--out", "{out}"}, 2, "objects.json",
       "objects.json",
       "{\"objects\": [{\"id\": 0, \"box\": {\"center\": [0, 0, \"x\"], \"yaw_rad\": 0, \"extent\": [1, 1, 1]}}]}\n"});
  add({"segment_pcd_lying_header", {"segment", "--cloud", "{f}", "--out", "{dir}/labels.pcd"}, 2, "cloud.pcd", "cloud.pcd",
       kPcdHeader + "WIDTH 100000000\nHEIGHT 1\nPOINTS 100000000\nDATA binary\n" + std::string(24, '\0')});
  add({"segment_pcd_points_mismatch", {"segment", "--cloud", "{f}", "--out", "{dir}/labels.pcd"}, 2, "cloud.pcd",
       "cloud.pcd", kPcdHeader + "WIDTH 3\nHEIGHT 1\nPOINTS 4\nDATA ascii\n0 0 1\n0 1 1\n1 0 1\n"});
  add({"segment_pcd_word", {"segment", "--cloud", "{f}", "--out", "{dir}/labels.pcd"}, 2, "cloud.pcd", "cloud.pcd",
       kPcdHeader + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n0 0 1\n0 one 1\n"});
  add({"segment_pcd_truncated", {"segment", "--cloud", "{f}", "--out", "{dir}/labels.pcd"}, 2, "cloud.pcd", "cloud.pcd",
       kPcdHeader + "WIDTH 10\nHEIGHT 1\nPOINTS 10\nDATA binary\n" + std::string(20, '\0')});
  add({"segment_pcd_size_field", {"segment", "--cloud", "{f}", "--out", "{dir}/labels.pcd"}, 2, "cloud.pcd", "cloud.pcd",
       "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\n"
       "DATA ascii\n0 0 1\n"});
  add({"segment_pcd_empty", {"segment", "--cloud", "{f}", "--out", "{dir}/labels.pcd"}, 2, "cloud.pcd", "cloud.pcd", ""});
  const std::pair<std::string, std::string> camera_yaml{"rec/camera.yaml", "fx: 525\nfy: 525\ncx: 319.5\ncy: 239.5\n"};
  add({"map_dataset_no_rgb_txt", {"map", "--dataset", "{dir}/rec", "--use-groundtruth-poses", "--out", "{out}"}, 2,
       "rgb.txt", "", "",
       {camera_yaml, {"rec/depth.txt", "1.0 depth/1.png\n"}, {"rec/groundtruth.txt", "1.0 0 0 0 0 0 0 1\n"}}});
  add({"map_dataset_no_camera_yaml", {"map", "--dataset", "{dir}/rec", "--out", "{out}"}, 2, "camera.yaml", "", "",
       {{"rec/rgb.txt", "1.0 rgb/1.png\n"}, {"rec/depth.txt", "1.0 depth/1.png\n"}}});
  add({"map_dataset_bad_line", {"map", "--dataset", "{dir}/rec", "--use-groundtruth-poses", "--out", "{out}"}, 2,
       "rgb.txt:2", "", "",
       {camera_yaml, {"rec/rgb.txt", "1.0 rgb/1.png\nonly-one-field\n"}, {"rec/depth.txt", "1.0 depth/1.png\n"},
        {"rec/groundtruth.txt", "1.0 0 0 0 0 0 0 1\n"}}});
  add({"map_dataset_bad_groundtruth", {"map", "--dataset", "{dir}/rec", "--use-groundtruth-poses", "--out", "{out}"}, 2,
       "groundtruth.txt", "", "",
       {camera_yaml, {"rec/rgb.txt", "1.0 rgb/1.png\n"}, {"rec/depth.txt", "1.0 depth/1.png\n"},
        {"rec/groundtruth.txt", "1.0 0 0 0 0 0 nan 1\n"}}});
  add({"map_dataset_no_images", {"map", "--dataset", "{dir}/rec", "--use-groundtruth-poses", "--out", "{out}"}, 2,
       "rgb/1.png", "", "",
       {{"rec/rgb.txt", "1.0 rgb/1.png\n"}, {"rec/depth.txt", "1.0 depth/1.png\n"},
        {"rec/groundtruth.txt", "1.0 0 0 0 0 0 0 1\n"}, camera_yaml}});

  // ---- opo run: its own flags and section; the recording is read as opo map reads it
  add({"run_start_count", {"run", "--dataset", kTum, "--start", "1 2", "--out", "{out}"}, 2, "--start"});
  add({"run_start_nan", {"run", "--dataset", kTum, "--start", "1 nan 0", "--out", "{out}"}, 2, "--start"});
  add({"run_method_unknown", {"run", "--dataset", kTum, "--method", "spiral", "--out", "{out}"}, 2, "--method"});
  add({"run_dataset_missing", {"run", "--dataset", "/nonexistent/recording", "--out", "{out}"}, 2, "/nonexistent/recording"});
  add({"run_robot_missing", {"run", "--dataset", kTum, "--robot", "/nonexistent/robot.yaml", "--out", "{out}"}, 2,
       "/nonexistent/robot.yaml"});
  add({"run_config_floor_tilt", {"run", "--dataset", kTum, "--config", "{f}", "--out", "{out}"}, 2, "max_tilt_deg",
       "run.yaml", "run:\n  floor:\n    max_tilt_deg: 95\n"});
  add({"run_config_share_nan", {"run", "--dataset", kTum, "--config", "{f}", "--out", "{out}"}, 2, "well_observed_share",
       "run.yaml", "run:\n  well_observed_share: .nan\n"});
  add({"run_config_duplicate", {"run", "--dataset", kTum, "--config", "{f}", "--out", "{out}"}, 2, "run.yaml:3", "run.yaml",
       "run:\n  max_plans: 3\n  max_plans: 4\n"});
  add({"run_dataset_bad_line", {"run", "--dataset", "{dir}/rec", "--use-groundtruth-poses", "--out", "{out}"}, 2,
       "rgb.txt:2", "", "",
       {camera_yaml, {"rec/rgb.txt", "1.0 rgb/1.png\nonly-one-field\n"}, {"rec/depth.txt", "1.0 depth/1.png\n"},
        {"rec/groundtruth.txt", "1.0 0 0 0 0 0 0 1\n"}}});
  add({"run_dataset_corrupt_image", {"run", "--dataset", "{dir}/rec", "--out", "{out}"}, 1, "1.png", "", "",
       {camera_yaml, {"rec/rgb.txt", "1.0 rgb/1.png\n"}, {"rec/depth.txt", "1.0 depth/1.png\n"},
        {"rec/rgb/1.png", "not a png"}, {"rec/depth/1.png", "not a png"}}});
  add({"run_out_is_a_file", {"run", "--dataset", kTum, "--use-groundtruth-poses", "--out", "{f}"}, 2, "out.txt", "out.txt",
       "a file\n"});

  // ---- outputs
  add({"plan_out_is_a_file", {"plan", "--object", kObject, "--out", "{f}"}, 2, "out.txt", "out.txt", "a file\n"});
  add({"plan_out_foreign_folder", {"plan", "--object", kObject, "--out", "{dir}/photos"}, 2, "photos", "", "",
       {{"photos/holiday.jpg", "jpeg"}}});
  add({"plan_out_unwritable", {"plan", "--object", kObject, "--out", "/proc/opo_out"}, 1, "/proc/opo_out"});
  add({"sim_out_foreign_folder", {"sim", "--scene", "bedroom", "--out", "{dir}/photos"}, 2, "photos", "", "",
       {{"photos/holiday.jpg", "jpeg"}}});
  add({"map_out_is_a_file", {"map", "--dataset", kTum, "--use-groundtruth-poses", "--out", "{f}"}, 2, "out.txt", "out.txt",
       "a file\n"});
  add({"segment_png_unwritable", {"segment", "--cloud", std::string(OPO_DATASETS_DIR) + "/mosd/test1.pcd", "--out",
                                  "{dir}/labels.pcd", "--png", "/proc/labels.png"}, 1, "/proc/labels.png"});
  return c;
}

// Every file under `dir` with its content (the output folder's state).
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> out;
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string rel = fs::relative(e.path(), dir).string();
    if (e.is_regular_file()) {
      std::ifstream f(e.path(), std::ios::binary);
      std::ostringstream s;
      s << f.rdbuf();
      out[rel] = s.str();
    } else {
      out[rel] = "<dir>";
    }
  }
  return out;
}

class CliBadInput : public ::testing::TestWithParam<BadInput> {};

TEST_P(CliBadInput, RejectedWithItsNameAndNothingWritten) {
  const BadInput& b = GetParam();
  const fs::path dir = fs::path(::testing::TempDir()) / "opo_bad_inputs" / b.name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path file = dir / (b.file_name.empty() ? "input" : b.file_name);
  if (!b.file_name.empty()) std::ofstream(file, std::ios::binary) << b.file_content;
  for (const auto& [name, content] : b.more_files) {
    fs::create_directories((dir / name).parent_path());
    std::ofstream(dir / name, std::ios::binary) << content;
  }
  // An earlier run in the output folder: the bad run must leave it as it is.
  const fs::path out = dir / "previous_run";
  fs::create_directories(out);
  std::ofstream(out / ".opo_output") << "";
  std::ofstream(out / "metrics.json") << "{\"earlier\": true}\n";
  std::vector<std::string> args;
  for (std::string a : b.args) {
    for (const auto& [key, value] : {std::pair<std::string, std::string>{"{f}", file.string()},
                                     {"{out}", out.string()}, {"{dir}", dir.string()}}) {
      const auto i = a.find(key);
      if (i != std::string::npos) a.replace(i, key.size(), value);
    }
    args.push_back(a);
  }
  const auto before = snapshot(dir);
  std::ostringstream o, e;
  const int code = apps::run_cli(args, o, e);
  const std::string err = e.str();
  EXPECT_EQ(code, b.code) << err;
  EXPECT_NE(err.find(b.names), std::string::npos) << "the message does not name '" << b.names << "': " << err;
  EXPECT_EQ(err.find("internal error"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  const auto after = snapshot(dir);
  for (const auto& [path, content] : after) {
    const auto it = before.find(path);
    EXPECT_TRUE(it != before.end() && it->second == content) << "the bad run wrote " << path;
  }
  for (const auto& [path, content] : before) EXPECT_TRUE(after.count(path)) << "the bad run removed " << path;
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Corpus, CliBadInput, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<BadInput>& p) { return p.param.name; });

// The corpus covers the classes with at least 3 rows each, and 100 rows in all.
TEST(CliBadInput, TheCorpusCoversEveryClass) {
  const std::vector<BadInput> all = cases();
  EXPECT_GE(all.size(), 100u);
  std::map<std::string, int> by_class;
  for (const BadInput& b : all) {
    EXPECT_FALSE(b.file_name.empty() && !b.file_content.empty()) << b.name;
    for (const char* cls : {"duplicate", "nan", "inf", "negative", "range", "pcd", "out_", "unknown", "missing"})
      by_class[cls] += b.name.find(cls) != std::string::npos;
  }
  for (const auto& [cls, n] : by_class) EXPECT_GE(n, 3) << cls;
}

}  // namespace
}  // namespace opo
