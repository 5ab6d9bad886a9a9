// What the active loop needs of a robot: its kinematics and camera, its arm encoders and chassis
// pose, and executing a whole-body trajectory while streaming the camera's frames. The
// simulator implements it (sim/sim_robot.h); so would a driver for a real robot.
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "opo/core/camera.h"
#include "opo/core/status.h"
#include "opo/perception/rgbd.h"
#include "opo/planning/trajectory.h"
#include "opo/robot/kinematics.h"

namespace opo {

// One camera frame captured while executing. rgbd.T_world_camera holds an external pose when
// the robot has one (motion capture; the simulator's truth): with tracking on, only the first
// frame's is used, as the known start.
struct RobotFrame {
  RgbdFrame rgbd;  // self-filtered: the robot's own body is not in the depth
  std::optional<Eigen::Isometry3d> T_world_camera_odom;  // chassis odometry + arm encoders
  // Where on the trajectory being executed the frame was captured: the state index, fractional
  // between states (while backing off after a contact: where the contact happened).
  double trajectory_index = 0.0;
};

// What the caller wants after a frame: go on, or stop where the robot is (to replan from there).
enum class FrameReply { kContinue, kStop };

// Called for every frame in capture order; a failing status stops the execution with that error.
using RobotFrameHandler = std::function<Result<FrameReply>(RobotFrame& frame)>;

struct Execution {
  double execution_time_s = 0.0;
  double chassis_path_length_m = 0.0;  // as the robot measured it
  int frames = 0;
  // The robot met an obstacle and stopped there, short of the trajectory's end: what it touched
  // ("the chassis into the wall"). Empty: the whole trajectory was executed.
  std::string contact;
  // Where it touched: the configuration at the last free frame before the contact, in the frame
  // the trajectory was planned in (the robot may have backed off since).
  std::optional<RobotConfig> contact_config;
  // The point of the touching body nearest the obstacle and the obstacle's surface normal there
  // (pointing out of the obstacle, toward the body), in the same frame; where the robot can
  // tell (a bumper, the arm's joint torques; the simulator knows).
  std::optional<Eigen::Vector3d> contact_point, contact_normal;
  // The frame handler asked to stop (FrameReply::kStop): the robot stopped at that frame's pose.
  bool stopped = false;
};

class Robot {
 public:
  virtual ~Robot() = default;
  virtual std::shared_ptr<const Kinematics> kinematics() const = 0;
  virtual const PinholeCamera& camera() const = 0;
  // The arm's encoders.
  virtual JointVector joints() const = 0;
  // The chassis pose (x, y, yaw) the robot reports. When localised() it is drift-free and the
  // active loop plans from it; otherwise the loop plans from the SLAM's camera pose and takes
  // from this pose only the kinematic chain's base frame and the yaw's winding.
  virtual Eigen::Vector3d chassis_pose() const = 0;
  virtual bool localised() const = 0;
  // Executes `trajectory`, planned from the chassis pose `planned_from` (the robot follows it
  // relative to where it is), time-parameterised within the robot's limits and taking at least
  // min_duration_s, and calls on_frame for every frame captured on the way. A stop request takes
  // effect at once (the simulator stops dead; a real robot brakes within its limits).
  virtual Result<Execution> execute(const Trajectory& trajectory, const Eigen::Vector3d& planned_from,
                                    double min_duration_s, const RobotFrameHandler& on_frame) = 0;
};

}  // namespace opo
