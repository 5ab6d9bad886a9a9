// opo plan: observation trajectory for one object (optimised or orbiting baseline).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <ostream>

#include "commands.h"
#include "opo/core/io.h"
#include "opo/core/output_set.h"
#include "opo/core/log.h"
#include "opo/planning/plan_io.h"
#include "opo/planning/plan_metrics.h"
#include "opo/planning/planner.h"
#include "opo/robot/robot_model.h"
#include "plan_figure.h"

namespace opo::apps {
namespace {

// "camera_linear 100 %": the limits that set at least 1 % of the execution time, largest first.
std::string execution_limits_text(const PlanMetrics& m) {
  std::vector<std::pair<double, int>> shares;
  for (int k = 0; k < kNumTimeLimits; ++k)
    if (m.execution_time_s > 0 && m.time_by_limit_s[k] >= 0.01 * m.execution_time_s)
      shares.push_back({m.time_by_limit_s[k] / m.execution_time_s, k});
  std::sort(shares.rbegin(), shares.rend());
  std::string text;
  for (const auto& [share, k] : shares) {
    if (!text.empty()) text += ", ";
    text += std::string(time_limit_name(static_cast<TimeLimit>(k))) + " " + std::to_string(std::lround(100 * share)) + " %";
  }
  return text.empty() ? "no motion" : text;
}

// The config as the common schema's planner section (opo sim --config reads it too).
std::string planner_section_yaml(const PlannerConfig& c) {
  ConfigWriter w;
  w.begin_section("planner");
  write_config(w, c);
  w.end_section();
  return w.str();
}

struct PlanOptions {
  std::string robot;  // empty: the data folder's robot/config/wam_diffdrive.yaml
  std::string object;
  std::string map;
  std::string objects;
  std::string object_id;
  std::string start;
  std::string start_joints;
  std::string method = "opo";
  int states = 0;
  std::string config;
  std::string jacobians;
  std::string out;
};

int run_plan(const PlanOptions& o, std::ostream& out, std::ostream& err) {
  const char* cmd = "plan";
  // ---- arguments
  if (o.object.empty() == o.objects.empty()) {
    return report_error(err, cmd, Status::invalid_argument("give exactly one of --object or --objects (with --object-id)"));
  }
  if (!o.objects.empty() && o.object_id.empty()) {
    return report_error(err, cmd, Status::invalid_argument("--objects needs --object-id"));
  }
  ObservationTarget target;
  if (!o.object.empty()) {
    auto v = parse_number_list(o.object, "--object (x y z yaw l w h)", 7);
    if (!v) return report_error(err, cmd, v.status());
    GravityBox box;
    box.center = {(*v)[0], (*v)[1], (*v)[2]};
    box.yaw_rad = (*v)[3];
    box.extent = {(*v)[4], (*v)[5], (*v)[6]};
    if (Status s = box.validate(); !s) return report_error(err, cmd, Status::invalid_argument("--object: " + s.message()));
    target = ObservationTarget::from_box(box);
  } else {
    auto t = load_target_from_objects_json(o.objects, o.object_id);
    if (!t) return report_error(err, cmd, t.status());
    target = *t;
  }
  PlanRequest req;
  req.target = target;
  if (!o.start.empty()) {
    auto v = parse_number_list(o.start, "--start (x y yaw)", 3);
    if (!v) return report_error(err, cmd, v.status());
    req.start_pose = Eigen::Vector3d((*v)[0], (*v)[1], (*v)[2]);
  }
  if (!o.start_joints.empty()) {
    auto v = parse_number_list(o.start_joints, "--start-joints (7 joint angles, rad)", kNumJoints);
    if (!v) return report_error(err, cmd, v.status());
    JointVector q;
    for (int k = 0; k < kNumJoints; ++k) q[k] = (*v)[k];
    req.start_joints = q;
  }
  PlannerConfig cfg;
  if (!o.config.empty()) {
    auto c = load_planner_config(o.config);
    if (!c) return report_error(err, cmd, c.status());
    cfg = *c;
  }
  if (o.states != 0) cfg.num_states = o.states;
  if (!o.jacobians.empty()) cfg.jacobians = o.jacobians == "numeric" ? JacobianMode::kNumeric : JacobianMode::kAnalytic;
  if (Status s = cfg.validate(); !s) return report_error(err, cmd, Status::invalid_argument(s.message()));
  auto robot = load_robot_yaml(o.robot.empty() ? default_robot_yaml() : o.robot);
  if (!robot) return report_error(err, cmd, robot.status());
  auto kin = std::make_shared<const Kinematics>(*robot);
  if (!o.map.empty()) {
    double res = 0.05;
    auto pts = load_octomap_occupied(o.map, cfg.floor_clearance_m, &res);
    if (!pts) return report_error(err, cmd, pts.status());
    // Field over the planning region: the object's surroundings out to twice the circle.
    const double R = 2.0 * paper_circle_radius(*robot, target.box) + 2.0;
    const Eigen::Vector3d c = target.box.center;
    req.map = std::make_shared<DistanceField>(*pts, Eigen::Vector3d(c.x() - R, c.y() - R, -0.2),
                                              Eigen::Vector3d(c.x() + R, c.y() + R, 2.5),
                                              std::max(res, cfg.map_resolution_m));
    log::info(log::cat("map: ", pts->size(), " occupied samples from ", o.map));
  }
  // The output set appears whole at the end, or not at all (a failed run leaves --out as it was).
  auto output = OutputSet::begin(o.out);
  if (!output) return report_error(err, cmd, output.status());

  // ---- plan
  const PlanMethod method = o.method == "orbit" ? PlanMethod::kOrbit : PlanMethod::kOpo;
  log::info(log::cat("planning (", plan_method_name(method), ", ", cfg.num_states, " states)"));
  auto plan = plan_observation(kin, req, cfg, method);
  if (!plan) return report_error(err, cmd, plan.status());
  const TimedTrajectory timing = time_parameterize(*kin, plan->trajectory);
  const PlanMetrics metrics = evaluate_plan(*kin, plan->trajectory, timing, target, req.map.get(),
                                            plan->planning_time_s);
  log::info(plan->solver.brief_report());

  // ---- outputs: everything is built in memory, written into the staging folder, then put in place.
  const PlanPhaseMetrics phases = evaluate_plan_phases(*kin, *plan, target, req.map.get());
  const std::string plan_json = plan_to_json(*kin, *plan, target, timing, metrics, phases);
  const std::string tum = camera_trajectory_tum(*kin, plan->trajectory, timing);
  const std::vector<unsigned char> png = render_plan_png(
      *kin, *plan, target, metrics, std::string("opo plan: ") + plan_method_name(method));
  for (const auto& [name, content] :
       std::vector<std::pair<std::string, std::string>>{{"plan.json", plan_json},
                                                        {"camera.tum", tum},
                                                        {"plan.png", std::string(png.begin(), png.end())},
                                                        {"config_used.yaml", "# opo plan " + std::string(kOpoVersion) +
                                                                                 ": the planner configuration of this run (--config reads it)\n" +
                                                                                 planner_section_yaml(cfg)}}) {
    if (Status s = (*output)->write(name, content); !s) return report_error(err, cmd, s);
  }
  if (Status s = (*output)->commit(); !s) return report_error(err, cmd, s);
  const std::string dir = o.out + "/";
  out << "plan (" << plan_method_name(method) << "): completeness " << metrics.completeness_rate
      << ", self-observation " << metrics.self_observation_rate << ", collisions "
      << metrics.collision_count << ", chassis path " << metrics.chassis_path_length_m
      << " m (sideways " << metrics.chassis_sideways_m << " m), execution " << metrics.execution_time_s << " s ("
      << execution_limits_text(metrics) << "), planning " << metrics.planning_time_s << " s\n"
      << "  observation phase: completeness " << phases.observation.completeness_rate << ", self-observation "
      << phases.observation.self_observation_rate << ", collisions " << phases.observation.collision_count
      << ", chassis path " << phases.observation.chassis_path_length_m << " m";
  if (phases.has_approach)
    out << "; approach (" << plan->approach_states << " states): chassis path " << phases.approach.chassis_path_length_m
        << " m, collisions " << phases.approach.collision_count
        << (plan->approach_crosses_blocked ? ", crosses cells where the chassis does not clear the map" : "");
  out << "\n";
  if (!plan->start_collision.empty()) out << "  the start collides: " << plan->start_collision << "\n";
  if (!plan->complete) out << "  incomplete: " << plan->incomplete_reason << "\n";
  out << "wrote " << dir << "plan.json, camera.tum, plan.png, config_used.yaml\n";
  return 0;
}

}  // namespace

Command make_plan_command() {
  auto o = std::make_shared<PlanOptions>();
  Command c;
  c.setup = [o](CLI::App& app) {
    CLI::App* sub = app.add_subcommand("plan", "Plan where to look: whole-body observation trajectory for one object");
    sub->add_option("--robot", o->robot, "robot YAML (default: wam_diffdrive.yaml of the data folder, see --data-dir)");
    sub->add_option("--object", o->object, "object box \"x y z yaw l w h\" (centre, yaw about +z, extent; m, rad)");
    sub->add_option("--objects", o->objects, "objects.json from opo map (use with --object-id)");
    sub->add_option("--object-id", o->object_id, "id of the object in --objects");
    sub->add_option("--map", o->map, "OctoMap (.bt/.ot) of obstacles");
    sub->add_option("--start", o->start, "robot's chassis pose \"x y yaw\" (default: on the circle)");
    sub->add_option("--start-joints", o->start_joints,
                    "robot's arm joints \"q1 .. q7\" (rad) at the start (default: the loop's posture)");
    sub->add_option("--method", o->method, "opo (optimised) or orbit (baseline)")
        ->check(CLI::IsMember({"opo", "orbit"}))->capture_default_str();
    sub->add_option("--states", o->states, "number of states N (default: config, 240)")->check(CLI::Range(8, 5000));
    sub->add_option("--config", o->config, "config YAML: its planner section, or the planner's keys at the top level (see config_used.yaml of any run)");
    sub->add_option("--jacobians", o->jacobians, "analytic or numeric (central differences, reference)")
        ->check(CLI::IsMember({"analytic", "numeric"}));
    sub->add_option("--out", o->out, "output folder")->required();
    return sub;
  };
  c.run = [o](std::ostream& out, std::ostream& err) { return run_plan(*o, out, err); };
  return c;
}

}  // namespace opo::apps
