#include "opo/robot/kinematics.h"

#include <cmath>
#include <stdexcept>

#include "opo/core/geometry.h"

namespace opo {

Eigen::Isometry3d dh_transform(const DhRow& row, double q) {
  const double th = q + row.theta_offset_rad;
  const double ct = std::cos(th), st = std::sin(th);
  const double ca = std::cos(row.alpha_rad), sa = std::sin(row.alpha_rad);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  // Rz(th) Tz(d) Tx(a) Rx(alpha)
  T.linear() << ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca;
  T.translation() << row.a_m * ct, row.a_m * st, row.d_m;
  return T;
}

const Eigen::Isometry3d& KinematicState::frame(int index) const {
  if (index == kChassisFrame) return T_world_chassis;
  if (index < 0 || index > kNumJoints) {
    throw std::out_of_range("KinematicState::frame: no frame " + std::to_string(index));
  }
  return T_world_frame[static_cast<std::size_t>(index)];
}

Kinematics::Kinematics(RobotModel robot) : robot_(std::move(robot)) {
  for (int k = 0; k < kNumJoints; ++k) {
    cos_alpha_[k] = std::cos(robot_.arm.dh[k].alpha_rad);
    sin_alpha_[k] = std::sin(robot_.arm.dh[k].alpha_rad);
  }
}

Eigen::Isometry3d Kinematics::dh(int k, double q) const {
  const DhRow& row = robot_.arm.dh[k];
  const double th = q + row.theta_offset_rad;
  const double ct = std::cos(th), st = std::sin(th);
  const double ca = cos_alpha_[k], sa = sin_alpha_[k];
  Eigen::Isometry3d T;
  T.linear() << ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca;
  T.translation() << row.a_m * ct, row.a_m * st, row.d_m;
  T.makeAffine();
  return T;
}

void Kinematics::compute(const RobotConfig& c, bool with_jacobians, KinematicState* s) const {
  s->T_world_chassis = se2_to_se3(c[0], c[1], c[2]);
  s->T_world_frame[0] = s->T_world_chassis * robot_.chassis.T_base_arm;
  for (int k = 1; k <= kNumJoints; ++k) {
    s->T_world_frame[k] = s->T_world_frame[k - 1] * dh(k - 1, c[2 + k]);
  }
  s->T_world_camera = s->T_world_frame[kNumJoints] * robot_.camera.T_ee_camera;
  s->sphere_centers_world.resize(robot_.spheres.size());
  for (std::size_t i = 0; i < robot_.spheres.size(); ++i) {
    const auto& sp = robot_.spheres[i];
    s->sphere_centers_world[i] = s->frame(sp.frame) * sp.center;
  }
  if (with_jacobians) add_jacobians(s);
}

void Kinematics::add_jacobians(KinematicState* s) const {
  s->J_camera = frame_jacobian(*s, kNumJoints, s->T_world_camera.translation());
  s->J_spheres.resize(robot_.spheres.size());
  for (std::size_t i = 0; i < robot_.spheres.size(); ++i) {
    s->J_spheres[i] = point_jacobian(*s, robot_.spheres[i].frame, s->sphere_centers_world[i]);
  }
}

KinematicState Kinematics::compute(const RobotConfig& c, bool with_jacobians) const {
  KinematicState s;
  compute(c, with_jacobians, &s);
  return s;
}

Eigen::Isometry3d Kinematics::camera_pose(const RobotConfig& c) const {
  Eigen::Isometry3d T = se2_to_se3(c[0], c[1], c[2]) * robot_.chassis.T_base_arm;
  for (int k = 1; k <= kNumJoints; ++k) T = T * dh(k - 1, c[2 + k]);
  return T * robot_.camera.T_ee_camera;
}

std::vector<bool> spheres_fixed_in_camera(const Kinematics& kin) {
  const std::size_t n = kin.robot().spheres.size();
  std::vector<bool> fixed(n, true);
  std::vector<Eigen::Vector3d> first(n);
  for (int trial = 0; trial < 8; ++trial) {
    RobotConfig c;
    for (int i = 0; i < kConfigDim; ++i) c[i] = std::sin(1.7 * trial + 0.9 * i) * (i < 3 ? 2.0 : 1.0);
    const KinematicState s = kin.compute(c);
    const Eigen::Isometry3d T_camera_world = s.T_world_camera.inverse();
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d p = T_camera_world * s.sphere_centers_world[k];
      if (trial == 0) first[k] = p;
      else if ((p - first[k]).norm() > 1e-9) fixed[k] = false;
    }
  }
  return fixed;
}

FrameJacobian Kinematics::frame_jacobian(const KinematicState& s, int frame,
                                         const Eigen::Vector3d& p) const {
  FrameJacobian J = FrameJacobian::Zero();
  const Eigen::Vector3d ez = Eigen::Vector3d::UnitZ();
  J(0, 0) = 1.0;  // d/dx
  J(1, 1) = 1.0;  // d/dy
  J.block<3, 1>(0, 2) = ez.cross(p - s.T_world_chassis.translation());
  J.block<3, 1>(3, 2) = ez;
  // Joint k rotates everything after it about the z axis of frame k-1.
  for (int k = 1; k <= std::min(frame, kNumJoints); ++k) {
    const Eigen::Isometry3d& T = s.T_world_frame[k - 1];
    const Eigen::Vector3d z = T.linear().col(2);
    J.block<3, 1>(0, 2 + k) = z.cross(p - T.translation());
    J.block<3, 1>(3, 2 + k) = z;
  }
  return J;
}

FrameJacobian Kinematics::twist_config_derivative(const KinematicState& s, int frame,
                                                  const Eigen::Vector3d& p,
                                                  const RobotConfig& rate) const {
  // Rotational columns in chain order: yaw (column 2) then joints 1..min(frame, 7).
  const int last = 2 + std::max(0, std::min(frame, kNumJoints));
  std::array<Eigen::Vector3d, kConfigDim> axis, origin;
  axis[2] = Eigen::Vector3d::UnitZ();
  origin[2] = s.T_world_chassis.translation();
  for (int k = 1; k <= std::min(frame, kNumJoints); ++k) {
    axis[2 + k] = s.T_world_frame[k - 1].linear().col(2);
    origin[2 + k] = s.T_world_frame[k - 1].translation();
  }
  FrameJacobian D = FrameJacobian::Zero();
  for (int j = 2; j <= last; ++j) {  // translations x, y change no column
    Eigen::Matrix<double, 6, 1> dV = Eigen::Matrix<double, 6, 1>::Zero();
    for (int i = 2; i <= last; ++i) {
      const Eigen::Vector3d r = p - origin[i];
      Eigen::Vector3d d_lin, d_ang;
      if (j <= i) {  // joint j moves axis i, its origin and the point together
        d_ang = axis[j].cross(axis[i]);
        d_lin = d_ang.cross(r) + axis[i].cross(axis[j].cross(r));
      } else {       // joint j after i: only the point moves
        d_ang.setZero();
        d_lin = axis[i].cross(axis[j].cross(p - origin[j]));
      }
      dV.head<3>() += d_lin * rate[i];
      dV.tail<3>() += d_ang * rate[i];
    }
    D.col(j) = dV;
  }
  return D;
}

PointJacobian Kinematics::point_jacobian(const KinematicState& s, int frame,
                                         const Eigen::Vector3d& p) const {
  return frame_jacobian(s, frame, p).topRows<3>();
}

}  // namespace opo
