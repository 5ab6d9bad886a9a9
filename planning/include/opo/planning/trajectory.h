// Whole-body trajectory: N states at t_i = i * dt. Each state holds the chassis pose and
// velocity (world frame, yaw unwrapped) and the arm joints and joint velocities.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "opo/core/box.h"

#include "opo/robot/robot_model.h"

namespace opo {

// State layout (kStateDim doubles): x y yaw | vx vy wz | q1..q7 | w1..w7.
constexpr int kStatePose = 0;
constexpr int kStateVel = 3;
constexpr int kStateJoints = 6;
constexpr int kStateJointVel = 6 + kNumJoints;
constexpr int kStateDim = 6 + 2 * kNumJoints;
using StateVector = Eigen::Matrix<double, kStateDim, 1>;

// Configuration (x, y, yaw, q) and its rate (vx, vy, wz, w) of a state.
RobotConfig state_config(const double* state);
RobotConfig state_config_rate(const double* state);
inline RobotConfig state_config(const StateVector& s) { return state_config(s.data()); }
StateVector make_state(const RobotConfig& config, const RobotConfig& rate);

struct Trajectory {
  double dt_s = 0.1;
  std::vector<StateVector> states;
  // The box the camera views along the trajectory (an observation plan's target): its distance
  // sets the camera's speed limit (CameraModel::linear_speed_limit_mps) wherever the
  // trajectory is timed. Without one (a look-around), the camera's cap alone applies.
  std::optional<GravityBox> view_target;

  int size() const { return static_cast<int>(states.size()); }
  double duration_s() const { return states.empty() ? 0.0 : dt_s * (size() - 1); }
  // Configuration at time t by linear interpolation of (x, y, yaw, q) between states.
  RobotConfig config_at(double t_s) const;
  // Chassis path length (sum of |Δ(x, y)| between states).
  double chassis_path_length_m() const;
  // Sum over the steps between states of the step's sideways part (body frame at the mean
  // heading): what a differential drive cannot do (0 for a plan it can execute).
  double chassis_sideways_m() const;
};

}  // namespace opo
