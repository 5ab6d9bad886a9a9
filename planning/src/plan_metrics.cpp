#include "opo/planning/plan_metrics.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "opo/core/geometry.h"
#include "opo/core/plane.h"

namespace opo {

namespace {
constexpr double kNearPlaneM = 0.05;  // the camera housing: anything closer is "in view"
}

bool object_completely_in_view(const PinholeCamera& cam, const ImageBox& fov,
                               const Eigen::Isometry3d& T_wc, const ObservationTarget& target) {
  const ProjectedBox pb = project_ellipsoid(target.ellipsoid, cam, T_wc);
  if (!pb.ok()) return false;
  const ImageBox image{0.0, 0.0, double(cam.width), double(cam.height)};
  if (!image.contains(pb.box)) return false;
  const Eigen::Isometry3d T_cw = T_wc.inverse();
  for (const auto& corner : target.box.corners()) {
    const auto uv = cam.project(T_cw * corner);
    if (!uv || !cam.in_image(*uv)) return false;
  }
  const double fill = std::max(pb.box.width() / fov.width(), pb.box.height() / fov.height());
  return fill >= 0.5;
}

ViewFrustum::ViewFrustum(const PinholeCamera& cam)
    : sides(frustum_planes(cam, ImageBox{0.0, 0.0, double(cam.width), double(cam.height)})) {}

bool ViewFrustum::touches(const Eigen::Vector3d& c, double r) const {
  if (c.z() < kNearPlaneM - r) return false;
  for (const Plane& p : sides) {
    if (p.signed_distance(c) < -r) return false;
  }
  return true;
}

bool sphere_in_frustum(const PinholeCamera& cam, const Eigen::Isometry3d& T_wc,
                       const Eigen::Vector3d& c_world, double r) {
  return ViewFrustum(cam).touches(T_wc.inverse() * c_world, r);
}

std::string configuration_collision(const Kinematics& kin, const KinematicState& s, const GravityBox& target_box,
                                    const DistanceField* map) {
  const RobotModel& robot = kin.robot();
  double deepest = 0.0;
  std::string what;
  for (std::size_t i = 0; i < robot.spheres.size(); ++i) {
    const AvoidanceSphere& sp = robot.spheres[i];
    const Eigen::Vector3d& p = s.sphere_centers_world[i];
    auto note = [&](double depth, const char* into) {
      if (!(depth > deepest)) return;
      deepest = depth;
      std::ostringstream os;
      os << "sphere " << i << " (" << (sp.on_arm() ? "arm" : "chassis") << ") " << depth << " m into " << into;
      what = os.str();
    };
    note(sp.radius_m - target_box.signed_distance(p), "the target's box");
    if (map && !map->empty()) note(sp.radius_m - map->cell_distance(p), "the map");
    if (sphere_through_floor(sp, p)) note(sp.radius_m - p.z(), "the floor");
  }
  return what;
}

PlanMetrics evaluate_plan(const Kinematics& kin, const Trajectory& traj,
                          const TimedTrajectory& timing, const ObservationTarget& target,
                          const DistanceField* map, double planning_time_s,
                          int samples_per_interval) {
  PlanMetrics m;
  const RobotModel& robot = kin.robot();
  const PinholeCamera& cam = robot.camera.intrinsics;
  const ImageBox fov = fov_box(cam, robot.camera.fov_margin_x_px, robot.camera.fov_margin_y_px);
  m.chassis_path_length_m = traj.chassis_path_length_m();
  m.chassis_sideways_m = traj.chassis_sideways_m();
  m.execution_time_s = timing.execution_time_s;
  m.time_by_limit_s = timing.time_by_limit_s;
  m.planning_time_s = planning_time_s;
  if (traj.states.empty()) return m;

  const ViewFrustum frustum(cam);
  KinematicState s;
  auto check = [&](const RobotConfig& c, bool* complete, bool* self_obs, bool* collide) {
    kin.compute(c, false, &s);
    *complete = object_completely_in_view(cam, fov, s.T_world_camera, target);
    *self_obs = false;
    *collide = false;
    const Eigen::Isometry3d T_cw = s.T_world_camera.inverse();
    for (std::size_t i = 0; i < robot.spheres.size() && !*self_obs; ++i)
      *self_obs = frustum.touches(T_cw * s.sphere_centers_world[i], robot.spheres[i].radius_m);
    *collide = !configuration_collision(kin, s, target.box, map).empty();
    return s.T_world_camera;
  };

  int n_complete = 0, n_self = 0;
  bool was_clear = false;
  std::vector<Eigen::Isometry3d> poses;
  std::vector<double> times;
  const int n = traj.size();
  for (int i = 0; i < n; ++i) {
    const JointVector q = state_config(traj.states[i]).tail<kNumJoints>();
    m.joint_limits_ok = m.joint_limits_ok && robot.within_joint_limits(q, 1e-6);
    const int subs = (i + 1 < n) ? samples_per_interval : 1;
    for (int k = 0; k < subs; ++k) {
      const double t = timing.t_s[i] + (i + 1 < n ? (timing.t_s[i + 1] - timing.t_s[i]) * k / subs : 0.0);
      const RobotConfig c = (i + 1 < n) ? timing.config_at(traj, t) : state_config(traj.states[i]);
      bool complete, self_obs, collide;
      poses.push_back(check(c, &complete, &self_obs, &collide));
      const double h = poses.back().translation().z();
      m.min_camera_height_m = poses.size() == 1 ? h : std::min(m.min_camera_height_m, h);
      times.push_back(t);
      n_complete += complete;
      n_self += self_obs;
      m.collision_count += collide;
      if (!collide) was_clear = true;
      if (collide && was_clear && m.first_collision_t_s < 0) m.first_collision_t_s = t;
      if (k == 0) {
        m.state_complete.push_back(complete);
        m.state_self_observed.push_back(self_obs);
      }
    }
  }
  m.samples = static_cast<int>(poses.size());
  m.completeness_rate = double(n_complete) / m.samples;
  m.self_observation_rate = double(n_self) / m.samples;

  // Camera speeds and accelerations by finite differences over executed time.
  std::vector<double> v(poses.size(), 0.0), w(poses.size(), 0.0);
  double sum_v = 0.0, sum_w = 0.0;
  int count = 0;
  for (std::size_t i = 1; i < poses.size(); ++i) {
    const double dt = times[i] - times[i - 1];
    if (dt <= 1e-9) continue;
    v[i] = (poses[i].translation() - poses[i - 1].translation()).norm() / dt;
    w[i] = rotation_angle_between(poses[i - 1].linear(), poses[i].linear()) / dt;
    m.max_camera_speed_mps = std::max(m.max_camera_speed_mps, v[i]);
    m.max_camera_angular_speed_radps = std::max(m.max_camera_angular_speed_radps, w[i]);
    sum_v += v[i];
    sum_w += w[i];
    ++count;
    if (i >= 2 && times[i - 1] - times[i - 2] > 1e-9) {
      const double dta = 0.5 * (times[i] - times[i - 2]);
      m.max_camera_accel_mps2 = std::max(m.max_camera_accel_mps2, std::abs(v[i] - v[i - 1]) / dta);
      m.max_camera_angular_accel_radps2 =
          std::max(m.max_camera_angular_accel_radps2, std::abs(w[i] - w[i - 1]) / dta);
    }
  }
  if (count > 0) {
    m.mean_camera_speed_mps = sum_v / count;
    m.mean_camera_angular_speed_radps = sum_w / count;
  }
  for (int i = 0; i < n; ++i) {
    const std::size_t idx = static_cast<std::size_t>(std::min(i * samples_per_interval + 1, m.samples - 1));
    m.state_camera_speed_mps.push_back(v[idx]);
  }
  return m;
}

const char* plan_phase_name(PlanPhase phase) {
  return phase == PlanPhase::kApproach ? "approach" : "observation";
}

PlanPhase state_phase(const Plan& plan, int state) {
  return state < plan.approach_states ? PlanPhase::kApproach : PlanPhase::kObservation;
}

PlanPhaseMetrics evaluate_plan_phases(const Kinematics& kin, const Plan& plan, const ObservationTarget& target,
                                      const DistanceField* map, int samples_per_interval) {
  auto slice = [&](int begin, int end) {  // states [begin, end)
    Trajectory t = plan.trajectory;
    t.states.assign(plan.trajectory.states.begin() + begin, plan.trajectory.states.begin() + end);
    return t;
  };
  auto evaluate = [&](const Trajectory& t) {
    return evaluate_plan(kin, t, time_parameterize(kin, t), target, map, 0.0, samples_per_interval);
  };
  PlanPhaseMetrics out;
  const int n = plan.trajectory.size(), a = std::clamp(plan.approach_states, 0, n);
  out.has_approach = a > 0;
  if (out.has_approach) out.approach = evaluate(slice(0, std::min(n, a + 1)));
  out.observation = evaluate(slice(a, n));
  return out;
}

}  // namespace opo
