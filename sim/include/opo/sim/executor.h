// Executor: follows a time-parameterised plan and emits frames at a fixed rate with the true
// configuration, the chassis odometry (with drift; arm encoders exact) and the camera twist.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <random>
#include <vector>

#include "opo/core/status.h"
#include "opo/planning/timing.h"
#include "opo/planning/trajectory.h"
#include "opo/robot/kinematics.h"
#include "opo/sim/sensor.h"

namespace opo {

struct ExecutorConfig {
  double frame_rate_hz = 10.0;
  // Chassis odometry drift (random walk, per step): translation noise as a fraction of the
  // distance driven, heading noise per metre driven and per radian turned.
  double odom_translation_noise = 0.02;
  double odom_yaw_noise_per_m = 0.01;
  double odom_yaw_noise_per_rad = 0.01;
  std::uint64_t seed = 7;
  Status validate() const;  // YAML: sim_robot.h
};

// Dead-reckoning chassis odometry: integrates the true motion increments with noise.
class ChassisOdometry {
 public:
  ChassisOdometry(const Eigen::Vector3d& start_pose, const ExecutorConfig& config);
  void update(const Eigen::Vector3d& true_pose);
  const Eigen::Vector3d& pose() const { return odom_; }

 private:
  ExecutorConfig config_;
  Eigen::Vector3d last_true_, odom_;
  std::mt19937_64 rng_;
};

struct ExecutedFrame {
  double t_s = 0.0;            // absolute time
  RobotConfig config_true = RobotConfig::Zero();
  RobotConfig config_odom = RobotConfig::Zero();  // odometry chassis pose, exact joints
  Eigen::Isometry3d T_world_camera_true = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_world_camera_odom = Eigen::Isometry3d::Identity();
  CameraTwist twist;           // camera velocity in the camera frame
  double trajectory_index = 0.0;  // the state index reached (TimedTrajectory::index_at)
};

// Frames while executing `traj` from absolute time t_start: one at every multiple of the frame
// period in [t_start, t_start + duration]. *next_frame_t is the absolute time of the next
// frame and advances; odometry is updated with every frame.
std::vector<ExecutedFrame> execute_plan(const Kinematics& kin, const Trajectory& traj, const TimedTrajectory& timing,
                                        double t_start, double* next_frame_t, const ExecutorConfig& config,
                                        ChassisOdometry* odometry);

// Camera twist (camera frame) at executed time t by central differences of the camera pose.
CameraTwist camera_twist_at(const Kinematics& kin, const Trajectory& traj, const TimedTrajectory& timing, double t);

}  // namespace opo
