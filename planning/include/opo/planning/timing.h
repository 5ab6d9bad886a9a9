// Time parameterisation shared by every method: each state interval takes the least time that
// keeps joint, chassis and camera speeds within the robot's limits (camera limits stand for what
// the SLAM front end tolerates). Execution time is what this executor needs.
#pragma once

#include <vector>

#include "opo/planning/trajectory.h"
#include "opo/robot/kinematics.h"

namespace opo {

struct TimedTrajectory {
  std::vector<double> t_s;  // executed time of every state (t_s[0] = 0)
  double execution_time_s = 0.0;
  // Configuration at executed time t (linear interpolation between states).
  RobotConfig config_at(const Trajectory& traj, double t) const;
};

TimedTrajectory time_parameterize(const Kinematics& kin, const Trajectory& traj,
                                  int substeps = 10);

// Least time for one interval between two configurations.
double segment_time_s(const Kinematics& kin, const RobotConfig& a, const RobotConfig& b,
                      int substeps = 10);

}  // namespace opo
