#include "opo/sim/executor.h"

#include <algorithm>
#include <cmath>

#include "opo/core/geometry.h"

namespace opo {

ChassisOdometry::ChassisOdometry(const Eigen::Vector3d& start, const ExecutorConfig& cfg)
    : config_(cfg), last_true_(start), odom_(start), rng_(cfg.seed) {}

void ChassisOdometry::update(const Eigen::Vector3d& p) {
  // Increment in the previous true chassis frame, applied to the odometry pose with noise.
  const double c = std::cos(last_true_.z()), s = std::sin(last_true_.z());
  const Eigen::Vector2d dw = p.head<2>() - last_true_.head<2>();
  const Eigen::Vector2d dl(c * dw.x() + s * dw.y(), -s * dw.x() + c * dw.y());
  const double dyaw = wrap_angle(p.z() - last_true_.z());
  const double dist = dl.norm();
  std::normal_distribution<double> g(0.0, 1.0);
  const Eigen::Vector2d dn = dl * (1.0 + config_.odom_translation_noise * g(rng_));
  const double yn = dyaw + (config_.odom_yaw_noise_per_m * dist + config_.odom_yaw_noise_per_rad * std::abs(dyaw)) * g(rng_);
  const double co = std::cos(odom_.z()), so = std::sin(odom_.z());
  odom_.x() += co * dn.x() - so * dn.y();
  odom_.y() += so * dn.x() + co * dn.y();
  odom_.z() += yn;
  last_true_ = p;
}

CameraTwist camera_twist_at(const Kinematics& kin, const Trajectory& traj, const TimedTrajectory& timing, double t) {
  constexpr double h = 0.005;
  const double t0 = std::max(0.0, t - h), t1 = std::min(timing.execution_time_s, t + h);
  CameraTwist tw;
  if (!(t1 > t0)) return tw;
  const Eigen::Isometry3d A = kin.camera_pose(timing.config_at(traj, t0));
  const Eigen::Isometry3d B = kin.camera_pose(timing.config_at(traj, t1));
  const Eigen::Isometry3d rel = A.inverse() * B;
  tw.linear_mps = rel.translation() / (t1 - t0);
  tw.angular_radps = so3_log(rel.linear()) / (t1 - t0);
  return tw;
}

std::vector<ExecutedFrame> execute_plan(const Kinematics& kin, const Trajectory& traj, const TimedTrajectory& timing,
                                        double t_start, double* next_frame_t, const ExecutorConfig& cfg,
                                        ChassisOdometry* odom) {
  std::vector<ExecutedFrame> out;
  const double period = 1.0 / cfg.frame_rate_hz;
  const double t_end = t_start + timing.execution_time_s;
  for (; *next_frame_t <= t_end + 1e-9; *next_frame_t += period) {
    const double t = std::clamp(*next_frame_t - t_start, 0.0, timing.execution_time_s);
    ExecutedFrame f;
    f.t_s = *next_frame_t;
    f.config_true = timing.config_at(traj, t);
    f.T_world_camera_true = kin.camera_pose(f.config_true);
    f.twist = camera_twist_at(kin, traj, timing, t);
    f.trajectory_index = timing.index_at(t);
    if (odom) odom->update(f.config_true.head<3>());
    f.config_odom = f.config_true;
    if (odom) f.config_odom.head<3>() = odom->pose();
    f.T_world_camera_odom = kin.camera_pose(f.config_odom);
    out.push_back(f);
  }
  return out;
}

}  // namespace opo
