#include "opo/planning/trajectory.h"

#include <algorithm>
#include <cmath>

namespace opo {

RobotConfig state_config(const double* s) {
  RobotConfig c;
  c << s[0], s[1], s[2], s[kStateJoints], s[kStateJoints + 1], s[kStateJoints + 2],
      s[kStateJoints + 3], s[kStateJoints + 4], s[kStateJoints + 5], s[kStateJoints + 6];
  return c;
}

RobotConfig state_config_rate(const double* s) {
  RobotConfig c;
  c.head<3>() = Eigen::Map<const Eigen::Vector3d>(s + kStateVel);
  c.tail<kNumJoints>() = Eigen::Map<const JointVector>(s + kStateJointVel);
  return c;
}

StateVector make_state(const RobotConfig& c, const RobotConfig& rate) {
  StateVector s;
  s.segment<3>(kStatePose) = c.head<3>();
  s.segment<3>(kStateVel) = rate.head<3>();
  s.segment<kNumJoints>(kStateJoints) = c.tail<kNumJoints>();
  s.segment<kNumJoints>(kStateJointVel) = rate.tail<kNumJoints>();
  return s;
}

RobotConfig Trajectory::config_at(double t) const {
  if (states.empty()) return RobotConfig::Zero();
  const double u = std::clamp(t / dt_s, 0.0, static_cast<double>(size() - 1));
  const int i = std::min(static_cast<int>(std::floor(u)), size() - 2);
  if (i < 0) return state_config(states[0]);
  const double a = u - i;
  return (1.0 - a) * state_config(states[i]) + a * state_config(states[i + 1]);
}

double Trajectory::chassis_path_length_m() const {
  double L = 0.0;
  for (int i = 1; i < size(); ++i) L += (states[i].head<2>() - states[i - 1].head<2>()).norm();
  return L;
}

double Trajectory::chassis_sideways_m() const {
  double s = 0.0;
  for (int i = 1; i < size(); ++i) {
    const StateVector& a = states[i - 1];
    const StateVector& b = states[i];
    const double ym = 0.5 * (a[kStatePose + 2] + b[kStatePose + 2]);
    s += std::abs(-std::sin(ym) * (b[kStatePose] - a[kStatePose]) + std::cos(ym) * (b[kStatePose + 1] - a[kStatePose + 1]));
  }
  return s;
}

}  // namespace opo
