// The mobile manipulator: differential-drive chassis -> mount -> standard-DH arm -> camera.
// Loaded from a robot YAML (schema in README.md, example robot/config/wam_diffdrive.yaml).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

#include "opo/core/camera.h"
#include "opo/core/status.h"

namespace opo {

// The configuration has 3 chassis variables (x, y, yaw) and kNumJoints arm joints.
constexpr int kNumJoints = 7;
constexpr int kConfigDim = 3 + kNumJoints;
using RobotConfig = Eigen::Matrix<double, kConfigDim, 1>;  // x_m, y_m, yaw_rad, q1..q7 (rad)
using JointVector = Eigen::Matrix<double, kNumJoints, 1>;

// Frame indices for spheres and kinematics: chassis, arm base (frame 0), frames 1..7.
constexpr int kChassisFrame = -1;
constexpr int kArmBaseFrame = 0;
std::string frame_name(int frame);  // "chassis", "arm_base", "1".."7"

struct DhRow {  // T_k = Rz(q_k + theta_offset) Tz(d) Tx(a) Rx(alpha)
  double a_m = 0.0;
  double alpha_rad = 0.0;
  double d_m = 0.0;
  double theta_offset_rad = 0.0;
};

struct JointLimit {
  double lower_rad = 0.0;
  double upper_rad = 0.0;
};

struct AvoidanceSphere {
  int frame = kChassisFrame;                          // frame the centre is expressed in
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // metres, in that frame
  double radius_m = 0.0;
  // Carried by an arm link (frames 1..7): it can move relative to the chassis and the floor.
  bool on_arm() const { return frame >= 1; }
};

struct ChassisModel {
  std::string type = "diff_drive";
  Eigen::Isometry3d T_base_arm = Eigen::Isometry3d::Identity();  // arm base in the chassis frame
  double max_linear_speed_mps = 0.5;
  double max_angular_speed_radps = 1.0;
  double footprint_radius_m = 0.3;
};

struct ArmModel {
  std::array<DhRow, kNumJoints> dh{};
  std::array<JointLimit, kNumJoints> joint_limits{};
  std::array<double, kNumJoints> max_joint_speed_radps{};
};

struct CameraModel {
  Eigen::Isometry3d T_ee_camera = Eigen::Isometry3d::Identity();  // optical frame in frame 7
  PinholeCamera intrinsics;
  double fov_margin_x_px = 120.0;
  double fov_margin_y_px = 90.0;
  // What the SLAM front end tolerates is image motion. Rotation moves every pixel alike
  // (fx * |w| px/s), bounded by max_angular_speed_radps. Translation moves the image of a point
  // at distance d by about fx * |v| / d px/s: while the camera views a target, its speed is
  // limited to max_target_image_speed_pxps * d / fx with d the distance from the camera centre
  // to the target's box, and never above max_linear_speed_mps (the cap without a target).
  double max_linear_speed_mps = 0.5;
  double max_angular_speed_radps = 0.5;
  double max_target_image_speed_pxps = 0.0;  // 0 = no image-motion limit: the cap alone
  // The camera's linear speed limit at distance d (m) from the viewed target. Below
  // kMinTargetDistanceM (inside the sensor's minimum range) the distance no longer scales it: a
  // camera at or inside the box still moves.
  static constexpr double kMinTargetDistanceM = 0.25;
  double linear_speed_limit_mps(double target_distance_m) const;
};

struct RobotModel {
  std::string name;
  ChassisModel chassis;
  ArmModel arm;
  CameraModel camera;
  std::vector<AvoidanceSphere> spheres;

  // Consistency of limits, radii, intrinsics; returns the first problem found.
  Status validate() const;
  // True when every joint is within its limits (tol in radians).
  bool within_joint_limits(const JointVector& q, double tol = 0.0) const;
};

// Loads and validates a robot YAML; errors name file, line and key.
Result<RobotModel> load_robot_yaml(const std::string& path);
Result<RobotModel> parse_robot_yaml(const std::string& text, const std::string& source_name);
// Serialises to the same schema (used for config_used.yaml next to outputs).
std::string robot_to_yaml(const RobotModel& robot);

}  // namespace opo
