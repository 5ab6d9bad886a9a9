// Forward kinematics of the mobile manipulator with analytic (geometric) Jacobians with respect
// to all kConfigDim configuration variables (x, y, yaw, q1..q7).
//
// Jacobian convention: a 6 x 10 frame Jacobian J maps configuration rates to the frame's
// twist in the world frame, rows 0-2 = linear velocity of the frame origin, rows 3-5 = angular
// velocity. A 3 x 10 point Jacobian maps rates to the velocity of a point fixed in a frame.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <vector>

#include "opo/robot/robot_model.h"

namespace opo {

using FrameJacobian = Eigen::Matrix<double, 6, kConfigDim>;
using PointJacobian = Eigen::Matrix<double, 3, kConfigDim>;

struct KinematicState {
  Eigen::Isometry3d T_world_chassis = Eigen::Isometry3d::Identity();
  // frames[0] = arm base, frames[k] = frame after DH row k (k = 1..7).
  std::array<Eigen::Isometry3d, kNumJoints + 1> T_world_frame;
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3d> sphere_centers_world;  // one per RobotModel::spheres entry

  // Filled only when requested.
  FrameJacobian J_camera = FrameJacobian::Zero();
  std::vector<PointJacobian> J_spheres;

  const Eigen::Isometry3d& frame(int index) const;  // kChassisFrame, kArmBaseFrame, 1..7
};

class Kinematics {
 public:
  explicit Kinematics(RobotModel robot);
  const RobotModel& robot() const { return robot_; }

  // Poses of every frame, the camera and every sphere centre; Jacobians when asked.
  KinematicState compute(const RobotConfig& config, bool with_jacobians = false) const;
  void compute(const RobotConfig& config, bool with_jacobians, KinematicState* state) const;
  // Fills the Jacobians (J_camera, J_spheres) of a state computed without them.
  void add_jacobians(KinematicState* state) const;

  // Convenience: camera pose only (cheapest path).
  Eigen::Isometry3d camera_pose(const RobotConfig& config) const;

  // Jacobian of a point fixed in `frame` (given in world coordinates at this state).
  PointJacobian point_jacobian(const KinematicState& state, int frame,
                               const Eigen::Vector3d& p_world) const;
  // Twist Jacobian of a frame whose origin is at p_world and which is rigidly attached to
  // `frame` (e.g. the camera, attached to frame 7).
  FrameJacobian frame_jacobian(const KinematicState& state, int frame,
                               const Eigen::Vector3d& p_world) const;
  // d(J(q) * rate)/dq for that frame: how its twist at a fixed configuration rate changes with
  // the configuration (6 x 10), analytically from the joint axes.
  FrameJacobian twist_config_derivative(const KinematicState& state, int frame,
                                        const Eigen::Vector3d& p_world,
                                        const RobotConfig& rate) const;

 private:
  // Transform of DH row k (0-based) at joint angle q; the row's constant alpha terms are cached.
  Eigen::Isometry3d dh(int k, double q_rad) const;

  RobotModel robot_;
  std::array<double, kNumJoints> cos_alpha_{}, sin_alpha_{};
};

// For each avoidance sphere: true when its position in the camera frame does not depend on the
// configuration (a sphere on the wrist centre or on frame 7 moves with the camera). No arm pose
// can move such a sphere out of (or into) the view, so view factors skip it.
std::vector<bool> spheres_fixed_in_camera(const Kinematics& kin);

// DH transform of one row at joint angle q.
Eigen::Isometry3d dh_transform(const DhRow& row, double q_rad);

}  // namespace opo
