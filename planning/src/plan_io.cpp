#include "opo/planning/plan_io.h"

#include <cstdio>

#include "opo/core/geometry.h"
#include "opo/core/json.h"

namespace opo {
namespace {

json::Json metrics_json(const PlanMetrics& m) {
  // Where the execution time goes: seconds set by each limit (the slowest one of each substep).
  json::Json by_limit = json::Json::object();
  for (int k = 0; k < kNumTimeLimits; ++k) by_limit[time_limit_name(static_cast<TimeLimit>(k))] = m.time_by_limit_s[k];
  return {{"samples", m.samples},
          {"completeness_rate", m.completeness_rate},
          {"self_observation_rate", m.self_observation_rate},
          {"collision_count", m.collision_count},
          {"min_camera_height_m", m.min_camera_height_m},
          {"joint_limits_ok", m.joint_limits_ok},
          {"max_camera_speed_mps", m.max_camera_speed_mps},
          {"mean_camera_speed_mps", m.mean_camera_speed_mps},
          {"max_camera_angular_speed_radps", m.max_camera_angular_speed_radps},
          {"mean_camera_angular_speed_radps", m.mean_camera_angular_speed_radps},
          {"max_camera_accel_mps2", m.max_camera_accel_mps2},
          {"max_camera_angular_accel_radps2", m.max_camera_angular_accel_radps2},
          {"chassis_path_length_m", m.chassis_path_length_m},
          {"chassis_sideways_m", m.chassis_sideways_m},
          {"execution_time_s", m.execution_time_s},
          {"execution_time_by_limit_s", by_limit},
          {"planning_time_s", m.planning_time_s}};
}

}  // namespace

std::string metrics_to_json_text(const PlanMetrics& m) { return json::dump(metrics_json(m)); }

std::string plan_to_json(const Kinematics& kin, const Plan& plan, const ObservationTarget& t,
                         const TimedTrajectory& timing, const PlanMetrics& metrics,
                         const PlanPhaseMetrics& phases) {
  json::Json j;
  j["method"] = plan_method_name(plan.method);
  j["robot"] = kin.robot().name;
  const Eigen::Quaterniond q(t.ellipsoid.rotation);
  j["object"] = {{"center", json::from_vector(t.box.center)},
                 {"yaw_rad", t.box.yaw_rad},
                 {"extent", json::from_vector(t.box.extent)},
                 {"ellipsoid",
                  {{"center", json::from_vector(t.ellipsoid.center)},
                   {"rotation_xyzw", {q.x(), q.y(), q.z(), q.w()}},
                   {"radii", json::from_vector(t.ellipsoid.radii)}}}};
  j["dt_s"] = plan.trajectory.dt_s;
  j["circle_radius_m"] = plan.circle_radius_m;
  j["approach_states"] = plan.approach_states;
  j["approach_crosses_blocked"] = plan.approach_crosses_blocked;
  if (!plan.start_collision.empty()) j["start_collision"] = plan.start_collision;
  if (!plan.cut_short.empty()) j["cut_short"] = plan.cut_short;
  // "complete", or "incomplete" with the reason (Plan::incomplete_reason).
  j["status"] = plan.complete ? "complete" : "incomplete";
  j["observation_complete_rate"] = plan.observation_complete_rate;
  if (!plan.complete) {
    j["incomplete_reason"] = plan.incomplete_reason;
    if (plan.feasibility.directions > 0)
      j["feasibility"] = {{"directions", plan.feasibility.directions},
                          {"blocked", plan.feasibility.blocked},
                          {"unframed", plan.feasibility.unframed},
                          {"max_radius_m", plan.feasibility.max_radius_m}};
  }
  j["states"] = json::Json::array();
  for (int i = 0; i < plan.trajectory.size(); ++i) {
    const StateVector& s = plan.trajectory.states[i];
    j["states"].push_back({{"t_s", i * plan.trajectory.dt_s},
                           {"phase", plan_phase_name(state_phase(plan, i))},
                           {"base", json::from_vector(s.segment<3>(kStatePose))},
                           {"base_vel", json::from_vector(s.segment<3>(kStateVel))},
                           {"joints", json::from_vector(s.segment<kNumJoints>(kStateJoints))},
                           {"joint_vel", json::from_vector(s.segment<kNumJoints>(kStateJointVel))}});
  }
  j["execution"] = json::Json::array();
  for (int i = 0; i < plan.trajectory.size(); ++i) {
    const StateVector& s = plan.trajectory.states[i];
    j["execution"].push_back({{"t_s", timing.t_s[i]},
                              {"base", json::from_vector(s.segment<3>(kStatePose))},
                              {"joints", json::from_vector(s.segment<kNumJoints>(kStateJoints))}});
  }
  j["metrics"] = metrics_json(metrics);
  j["metrics_by_phase"] = {{"observation", metrics_json(phases.observation)}};
  if (phases.has_approach) j["metrics_by_phase"]["approach"] = metrics_json(phases.approach);
  const SolverSummary& sv = plan.solver;
  j["solver"] = {{"optimised", sv.ran},
                 {"jacobians", sv.jacobians},
                 {"iterations", sv.iterations},
                 {"initial_cost", sv.initial_cost},
                 {"final_cost", sv.final_cost},
                 {"initial_factor_cost", sv.initial_factor_cost},
                 {"final_factor_cost", sv.final_factor_cost},
                 {"solve_time_s", sv.time_s},
                 {"termination", sv.termination},
                 {"report", sv.brief_report()}};
  return json::dump(j);
}

std::string camera_trajectory_tum(const Kinematics& kin, const Trajectory& traj,
                                  const TimedTrajectory& timing) {
  std::string out = "# camera trajectory (T_world_camera, optical frame): t tx ty tz qx qy qz qw\n";
  char line[256];
  for (int i = 0; i < traj.size(); ++i) {
    const Eigen::Isometry3d T = kin.camera_pose(state_config(traj.states[i]));
    const Eigen::Quaterniond q(T.linear());
    const Eigen::Vector3d p = T.translation();
    std::snprintf(line, sizeof(line), "%.6f %.6f %.6f %.6f %.6f %.6f %.6f %.6f\n", timing.t_s[i],
                  p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w());
    out += line;
  }
  return out;
}

Result<ObservationTarget> load_target_from_objects_json(const std::string& path,
                                                        const std::string& id) {
  auto j = json::load_file(path);
  if (!j) return j.status();
  if (!j->contains("objects") || !(*j)["objects"].is_array()) {
    return Status::parse_error(path + ": expected an 'objects' list");
  }
  std::string ids;
  const auto& objs = (*j)["objects"];
  for (std::size_t i = 0; i < objs.size(); ++i) {
    const auto& o = objs[i];
    const std::string oid = o.contains("id") ? (o["id"].is_string() ? o["id"].get<std::string>() : o["id"].dump()) : "";
    ids += (ids.empty() ? "" : ", ") + oid;
    if (oid != id) continue;
    const std::string where = path + ": objects[" + std::to_string(i) + "]";
    auto center = json::get_numbers(o, "center", where, 3);
    if (!center) return center.status();
    auto yaw = json::get_number(o, "yaw_rad", where);
    if (!yaw) return yaw.status();
    auto extent = json::get_numbers(o, "extent", where, 3);
    if (!extent) return extent.status();
    GravityBox box;
    box.center = {(*center)[0], (*center)[1], (*center)[2]};
    box.yaw_rad = *yaw;
    box.extent = {(*extent)[0], (*extent)[1], (*extent)[2]};
    if (Status s = box.validate(); !s) return Status::parse_error(where + ": " + s.message());
    ObservationTarget t = ObservationTarget::from_box(box);
    if (o.contains("ellipsoid")) {
      const auto& e = o["ellipsoid"];
      auto ec = json::get_numbers(e, "center", where + ".ellipsoid", 3);
      auto eq = json::get_numbers(e, "rotation_xyzw", where + ".ellipsoid", 4);
      auto er = json::get_numbers(e, "radii", where + ".ellipsoid", 3);
      if (!ec) return ec.status();
      if (!eq) return eq.status();
      if (!er) return er.status();
      auto q = quaternion_from_xyzw((*eq)[0], (*eq)[1], (*eq)[2], (*eq)[3]);
      if (!q) return Status::parse_error(where + ".ellipsoid.rotation_xyzw: " + q.status().message());
      t.ellipsoid.center = {(*ec)[0], (*ec)[1], (*ec)[2]};
      t.ellipsoid.rotation = q->toRotationMatrix();
      t.ellipsoid.radii = {(*er)[0], (*er)[1], (*er)[2]};
      if (Status s = t.ellipsoid.validate(); !s) return Status::parse_error(where + ".ellipsoid: " + s.message());
    }
    return t;
  }
  return Status::not_found(path + ": no object with id '" + id + "' (ids: " + ids + ")");
}

}  // namespace opo
