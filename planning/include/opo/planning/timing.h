// Time parameterisation shared by every method: each state interval takes the least time that
// keeps joint, chassis and camera speeds within the robot's limits (camera limits stand for what
// the SLAM front end tolerates: the camera's linear limit grows with its distance to the viewed
// target, CameraModel::linear_speed_limit_mps). Execution time is what this executor needs.
#pragma once

#include <array>
#include <vector>

#include "opo/planning/trajectory.h"
#include "opo/robot/kinematics.h"

namespace opo {

// The limit that sets a stretch of the execution time: the slowest of them.
enum class TimeLimit { kChassisLinear, kChassisAngular, kJoint, kCameraLinear, kCameraAngular };
constexpr int kNumTimeLimits = 5;
// chassis_linear, chassis_angular, joint, camera_linear, camera_angular
const char* time_limit_name(TimeLimit limit);
using TimeByLimit = std::array<double, kNumTimeLimits>;  // seconds, indexed by TimeLimit

struct TimedTrajectory {
  std::vector<double> t_s;  // executed time of every state (t_s[0] = 0)
  double execution_time_s = 0.0;
  // Where the time goes: the execution time summed by the limit that set it (sums to
  // execution_time_s).
  TimeByLimit time_by_limit_s{};
  // Configuration at executed time t (linear interpolation between states).
  RobotConfig config_at(const Trajectory& traj, double t) const;
  // The state index reached at executed time t, fractional between states.
  double index_at(double t) const;
};

TimedTrajectory time_parameterize(const Kinematics& kin, const Trajectory& traj,
                                  int substeps = 10);

// Least time for one interval between two configurations; *by_limit (when given) accumulates
// each substep's time under the limit that set it. view_target (may be null): the box the
// camera views, whose distance sets the camera's linear speed limit.
double segment_time_s(const Kinematics& kin, const RobotConfig& a, const RobotConfig& b,
                      int substeps = 10, TimeByLimit* by_limit = nullptr,
                      const GravityBox* view_target = nullptr);

}  // namespace opo
