// The simulated robot behind the Robot interface: it executes trajectories open loop from where
// it truly is (chassis odometry drifting, arm encoders exact), renders each frame with the
// Kinect-like sensor model, removes its own body from the depth (a self filter, as
// robot_self_filter does on a real robot) and keeps the truth of every frame for evaluation.
#pragma once

#include <memory>
#include <vector>

#include "opo/active/robot.h"
#include "opo/core/config.h"
#include "opo/sim/collider.h"
#include "opo/sim/executor.h"
#include "opo/sim/renderer.h"
#include "opo/sim/scene.h"
#include "opo/sim/sensor.h"

namespace opo {

// The preset's fidelity, a label carried into every output: `quick` (config/sim_quick.yaml)
// trades the sensor's resolution and frame rate for speed and is for iteration, not for results.
enum class SimFidelity { kFull, kQuick };
const char* sim_fidelity_name(SimFidelity f);

struct SimRobotConfig {
  SimFidelity fidelity = SimFidelity::kFull;
  // The camera's image size relative to the robot model's (intrinsics and FOV margins scaled).
  double image_scale = 1.0;
  SensorModelConfig sensor;
  ExecutorConfig executor;
  // Depth pixels of the robot's own body, which the encoders and the robot model place exactly
  // relative to the camera, are removed (grown by this many pixels for the model's edges).
  bool self_filter = true;
  int self_filter_padding_px = 2;
  // The robot reports its true chassis pose as drift-free (mapping with the true poses).
  bool localised = false;
  // Collision physics: a chassis footprint that would enter a wall, or a sphere of the robot
  // model that would enter a wall or an object's mesh, stops the robot there; the execution
  // reports the contact (Execution).
  bool physics = true;
  // After a contact the robot backs out along the way it came (the plan's executed
  // configurations in reverse) for up to this chassis distance, or to the plan's start, as a
  // bumper recovery does: the next plan starts from a free pose (0 = stay where it stopped).
  double contact_back_off_m = 0.3;
  Status validate() const;
};
void read_config(const yaml::Reader& r, SimRobotConfig* c);
void write_config(ConfigWriter& w, const SimRobotConfig& c);
void read_config(const yaml::Reader& r, SensorModelConfig* c);
void write_config(ConfigWriter& w, const SensorModelConfig& c);
void read_config(const yaml::Reader& r, ExecutorConfig* c);
void write_config(ConfigWriter& w, const ExecutorConfig& c);

// What really happened at one frame.
struct SimTruthFrame {
  RobotConfig config = RobotConfig::Zero();
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_world_camera_odom = Eigen::Isometry3d::Identity();  // chassis odometry + exact arm
  SensorStats sensor;          // the sensor model's pixel counts (robot pixels, image motion, ...)
  bool collision = false;      // a chassis sphere reaches into an object's mesh
  bool floor_contact = false;  // an arm sphere reaches below the floor (z < r) or the camera below z = 0
};

// How far the robot reaches into the room's walls or the objects' meshes (m; <= 0: free), and what
// the deepest contact is: the chassis footprint disc against the walls, and every sphere of the
// robot model (chassis and arm) against the walls and the objects' triangles.
struct SimContact {
  double depth_m = -1e9;
  std::string what;  // "the wall", "the chassis into the bed", ...
  // The deepest sphere's point nearest the obstacle, and the obstacle's outward normal there
  // (the negative gradient of that sphere's clearance, by central differences); world frame.
  Eigen::Vector3d point = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::Zero();
};
SimContact sim_contact(const Scene& scene, const MeshCollider& objects, const Kinematics& kin, const RobotConfig& config);

class SimRobot : public Robot {
 public:
  SimRobot(const Scene& scene, const SimRobotConfig& config);

  std::shared_ptr<const Kinematics> kinematics() const override { return kin_; }
  const PinholeCamera& camera() const override { return scene_.robot.camera.intrinsics; }
  JointVector joints() const override { return current_.tail<kNumJoints>(); }
  // The true pose: a drift-free localisation when `localised`, otherwise used by the active loop
  // only for the arm's base frame and the yaw's winding.
  Eigen::Vector3d chassis_pose() const override { return current_.head<3>(); }
  bool localised() const override { return cfg_.localised; }
  Result<Execution> execute(const Trajectory& trajectory, const Eigen::Vector3d& planned_from, double min_duration_s,
                            const RobotFrameHandler& on_frame) override;

  const std::vector<SimTruthFrame>& truth() const { return truth_; }
  double ms_render() const { return ms_render_; }
  double ms_sensor() const { return ms_sensor_; }

 private:
  // The trajectory planned from `planned_from` moved rigidly to start where the robot is.
  Trajectory moved_to_truth(Trajectory traj, const Eigen::Vector3d& planned_from) const;
  // The inverse: a true configuration of the current execution in the plan's frame.
  RobotConfig planned_config(RobotConfig truth, const Eigen::Vector3d& planned_from) const;
  // A true world point in the plan's frame (the same move as planned_config's).
  Eigen::Vector3d planned_point(const Eigen::Vector3d& truth, const Eigen::Vector3d& planned_from) const;
  SimTruthFrame truth_of(const ExecutedFrame& ef, const SensorStats& stats) const;

  const Scene& scene_;
  SimRobotConfig cfg_;
  std::shared_ptr<Kinematics> kin_;
  ChassisOdometry odom_;
  Renderer renderer_;
  std::unique_ptr<MeshCollider> collider_;  // the objects' meshes, for the physics
  std::vector<std::string> instance_labels_;  // the scene's class label per instance id
  RobotConfig current_ = RobotConfig::Zero();
  Eigen::Vector3d truth_start_ = Eigen::Vector3d::Zero();  // the current execution's true start
  std::vector<SimTruthFrame> truth_;
  double clock_ = 0.0, next_frame_t_ = 0.0, ms_render_ = 0.0, ms_sensor_ = 0.0;
  double path_m_ = 0.0;  // the true chassis path since the start
  std::uint64_t frame_index_ = 0;
};

}  // namespace opo
