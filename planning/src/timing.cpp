#include "opo/planning/timing.h"

#include <algorithm>
#include <cmath>

#include "opo/core/geometry.h"

namespace opo {

const char* time_limit_name(TimeLimit limit) {
  switch (limit) {
    case TimeLimit::kChassisLinear: return "chassis_linear";
    case TimeLimit::kChassisAngular: return "chassis_angular";
    case TimeLimit::kJoint: return "joint";
    case TimeLimit::kCameraLinear: return "camera_linear";
    case TimeLimit::kCameraAngular: return "camera_angular";
  }
  return "unknown";
}

double segment_time_s(const Kinematics& kin, const RobotConfig& a, const RobotConfig& b,
                      int substeps, TimeByLimit* by_limit, const GravityBox* view_target) {
  const RobotModel& r = kin.robot();
  double total = 0.0;
  Eigen::Isometry3d prev = kin.camera_pose(a);
  for (int s = 1; s <= substeps; ++s) {
    const RobotConfig c0 = a + (b - a) * (double(s - 1) / substeps);
    const RobotConfig c1 = a + (b - a) * (double(s) / substeps);
    const Eigen::Isometry3d cur = kin.camera_pose(c1);
    // The substep's time under each limit; the largest sets it (the first of equals wins).
    TimeByLimit need{};
    need[int(TimeLimit::kChassisLinear)] = (c1.head<2>() - c0.head<2>()).norm() / r.chassis.max_linear_speed_mps;
    need[int(TimeLimit::kChassisAngular)] = std::abs(c1[2] - c0[2]) / r.chassis.max_angular_speed_radps;
    for (int k = 0; k < kNumJoints; ++k) {
      need[int(TimeLimit::kJoint)] =
          std::max(need[int(TimeLimit::kJoint)], std::abs(c1[3 + k] - c0[3 + k]) / r.arm.max_joint_speed_radps[k]);
    }
    const Eigen::Vector3d mid = 0.5 * (cur.translation() + prev.translation());
    const double limit = view_target ? r.camera.linear_speed_limit_mps(std::max(0.0, view_target->signed_distance(mid)))
                                     : r.camera.max_linear_speed_mps;
    need[int(TimeLimit::kCameraLinear)] = (cur.translation() - prev.translation()).norm() / limit;
    need[int(TimeLimit::kCameraAngular)] =
        rotation_angle_between(prev.linear(), cur.linear()) / r.camera.max_angular_speed_radps;
    const auto slowest = std::max_element(need.begin(), need.end());
    if (by_limit) (*by_limit)[static_cast<std::size_t>(slowest - need.begin())] += *slowest;
    total += *slowest;
    prev = cur;
  }
  return total;
}

TimedTrajectory time_parameterize(const Kinematics& kin, const Trajectory& traj, int substeps) {
  TimedTrajectory out;
  out.t_s.assign(traj.states.size(), 0.0);
  for (int i = 1; i < traj.size(); ++i) {
    out.t_s[i] = out.t_s[i - 1] + segment_time_s(kin, state_config(traj.states[i - 1]),
                                                 state_config(traj.states[i]), substeps, &out.time_by_limit_s,
                                                 traj.view_target ? &*traj.view_target : nullptr);
  }
  out.execution_time_s = out.t_s.empty() ? 0.0 : out.t_s.back();
  return out;
}

double TimedTrajectory::index_at(double t) const {
  if (t_s.size() < 2 || t <= 0.0) return 0.0;
  if (t >= t_s.back()) return static_cast<double>(t_s.size() - 1);
  const auto it = std::upper_bound(t_s.begin(), t_s.end(), t);
  const int i = static_cast<int>(it - t_s.begin()) - 1;
  const double span = t_s[i + 1] - t_s[i];
  return i + (span > 0 ? (t - t_s[i]) / span : 0.0);
}

RobotConfig TimedTrajectory::config_at(const Trajectory& traj, double t) const {
  if (traj.states.empty()) return RobotConfig::Zero();
  if (t <= 0.0 || traj.size() == 1) return state_config(traj.states.front());
  if (t >= t_s.back()) return state_config(traj.states.back());
  const double x = index_at(t);
  const int i = static_cast<int>(x);
  const double a = x - i;
  return (1 - a) * state_config(traj.states[i]) + a * state_config(traj.states[i + 1]);
}

}  // namespace opo
