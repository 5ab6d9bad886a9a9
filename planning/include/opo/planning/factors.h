// Factors of the observation-pose factor graph (paper §3-6). Each factor is a small class with
// its residual and analytic Jacobian, independent of the solver (the Ceres adapter lives in
// planner.cpp). Jacobians are row-major (num_residuals x kStateDim) per state, like Ceres.
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "opo/core/box.h"
#include "opo/core/camera.h"
#include "opo/core/ellipsoid.h"
#include "opo/planning/distance_field.h"
#include "opo/planning/planner_config.h"
#include "opo/planning/trajectory.h"
#include "opo/robot/kinematics.h"

namespace opo {

// What the factors need to know about the problem; owned by the planner, shared by factors.
struct PlanningContext {
  std::shared_ptr<const Kinematics> kinematics;
  Ellipsoid target;            // the object model the camera must see completely
  GravityBox target_box;       // the object's box (kept out of by every sphere)
  ImageBox fov;                // image shrunk by the robot's FOV margins
  PlannerConfig config;
  std::shared_ptr<const DistanceField> obstacles;  // may be null: no map
  std::vector<bool> sphere_fixed_in_camera;        // spheres_fixed_in_camera(); empty = none
  const PinholeCamera& camera() const { return kinematics->robot().camera.intrinsics; }
};

// The four parts of a state; a factor declares the parts it reads so the solver can give it
// smaller Jacobian blocks (its residuals must not depend on the other parts).
enum StatePart { kPartPose = 0, kPartVel = 1, kPartJoints = 2, kPartJointVel = 3 };
constexpr int kStatePartOffset[4] = {kStatePose, kStateVel, kStateJoints, kStateJointVel};
constexpr int kStatePartSize[4] = {3, 3, kNumJoints, kNumJoints};
using PartMask = std::array<bool, 4>;

class Factor {
 public:
  explicit Factor(std::shared_ptr<const PlanningContext> ctx) : ctx_(std::move(ctx)) {}
  virtual ~Factor() = default;
  virtual const char* name() const = 0;
  virtual int num_residuals() const = 0;
  virtual int num_states() const { return 1; }  // 1, or 2 consecutive states
  virtual PartMask parts() const { return {true, true, true, true}; }
  // states[k]: kStateDim doubles. jacobians may be null, or jacobians[k] may be null.
  virtual void evaluate(const double* const* states, double* residuals,
                        double** jacobians) const = 0;

 protected:
  std::shared_ptr<const PlanningContext> ctx_;
};

// Any factor with its residuals (and Jacobians) multiplied by a constant weight: e.g. the
// completeness factor ramping in along the approach, where the camera is still turning toward
// the object.
class ScaledFactor : public Factor {
 public:
  ScaledFactor(std::shared_ptr<const Factor> inner, double weight)
      : Factor(nullptr), inner_(std::move(inner)), weight_(weight) {}
  const char* name() const override { return inner_->name(); }
  int num_residuals() const override { return inner_->num_residuals(); }
  int num_states() const override { return inner_->num_states(); }
  PartMask parts() const override { return inner_->parts(); }
  void evaluate(const double* const* s, double* r, double** J) const override;
  double weight() const { return weight_; }

 private:
  std::shared_ptr<const Factor> inner_;
  double weight_;
};

// Object completeness (eq. 19): box of the projected ellipsoid vs the FOV box, either fitted to
// the predicted aspect ratio (4 residuals) or as a hinge "inside and at least this full" (5).
// Projection failures (behind / inside / not an ellipse) give a bounded residual whose gradient
// turns the camera toward the object and backs it away.
class CompletenessFactor : public Factor {
 public:
  using Factor::Factor;
  PartMask parts() const override { return {true, false, true, false}; }
  const char* name() const override { return "completeness"; }
  int num_residuals() const override;
  void evaluate(const double* const* s, double* r, double** J) const override;
};

// Self-observation prevention (eq. 21-24): every sphere strictly below the bottom FOV plane:
// E_i = D_i + r_i + e_p, residual max(0, E_i) / sigma. Penetration from FCL (sphere vs
// halfspace, contacts on) where the cheap signed-distance test says the hinge is active.
class SelfObservationFactor : public Factor {
 public:
  using Factor::Factor;
  PartMask parts() const override { return {true, false, true, false}; }
  const char* name() const override { return "self_observation"; }
  int num_residuals() const override;
  void evaluate(const double* const* s, double* r, double** J) const override;
};

// Constant-velocity GP prior between consecutive states (eq. 25-27), for the chassis (pose and
// velocity) or the arm (joints and joint velocities).
class SmoothnessFactor : public Factor {
 public:
  enum class Body { kChassis, kArm };
  SmoothnessFactor(std::shared_ptr<const PlanningContext> ctx, double dt_s, Body body);
  const char* name() const override { return "smoothness"; }
  int num_residuals() const override { return 2 * (body_ == Body::kChassis ? 3 : kNumJoints); }
  int num_states() const override { return 2; }
  PartMask parts() const override {
    const bool c = body_ == Body::kChassis;
    return {c, c, !c, !c};
  }
  void evaluate(const double* const* s, double* r, double** J) const override;

 private:
  double dt_;
  Body body_;
};

// Path efficiency: a weak prior pulling the chassis velocity to zero, so among the loops that
// satisfy the other factors the shortest is preferred.
class ChassisSpeedPriorFactor : public Factor {
 public:
  using Factor::Factor;
  const char* name() const override { return "path_efficiency"; }
  int num_residuals() const override { return 2; }
  PartMask parts() const override { return {false, true, false, false}; }
  void evaluate(const double* const* s, double* r, double** J) const override;
};

// Keeps the chassis within the observation loop: max(0, |p_xy - c_xy| - r(phi)) / sigma (with
// a 1 cm quadratic onset, so it is C1 in the distance), c the object's centre, r(phi) the bound
// at the state's azimuth phi about c (bound[k] at phi = 2 pi k / n, linear in between; one value
// = a circle). As in the paper (the chassis keeps to its 0.85 R circle while the arm does the
// looking), completeness may move the camera but not widen the loop beyond the orbit's.
class LoopBoundFactor : public Factor {
 public:
  LoopBoundFactor(std::shared_ptr<const PlanningContext> ctx, std::vector<double> bound_m)
      : Factor(std::move(ctx)), bound_m_(std::move(bound_m)) {}
  const char* name() const override { return "loop_bound"; }
  int num_residuals() const override { return 1; }
  PartMask parts() const override { return {true, false, false, false}; }
  void evaluate(const double* const* s, double* r, double** J) const override;

 private:
  std::vector<double> bound_m_;
};

// Pose (and optionally velocity) of a state pulled to a target (start / end factors).
class StatePriorFactor : public Factor {
 public:
  StatePriorFactor(std::shared_ptr<const PlanningContext> ctx, StateVector target,
                   bool include_velocity, double sigma);
  const char* name() const override { return "end"; }
  int num_residuals() const override { return include_velocity_ ? kStateDim : 3 + kNumJoints; }
  PartMask parts() const override {
    return {true, include_velocity_, true, include_velocity_};
  }
  void evaluate(const double* const* s, double* r, double** J) const override;

 private:
  StateVector target_;
  bool include_velocity_;
  double sigma_;
};

// Joint limits (with a margin) as hinges, one row per joint.
class JointLimitFactor : public Factor {
 public:
  using Factor::Factor;
  PartMask parts() const override { return {false, false, true, false}; }
  const char* name() const override { return "joint_limits"; }
  int num_residuals() const override { return kNumJoints; }
  void evaluate(const double* const* s, double* r, double** J) const override;
};

// Speed limits as hinges: joints (7), chassis linear and angular (2).
class SpeedLimitFactor : public Factor {
 public:
  using Factor::Factor;
  const char* name() const override { return "speed_limits"; }
  int num_residuals() const override { return kNumJoints + 2; }
  PartMask parts() const override { return {false, true, false, true}; }
  void evaluate(const double* const* s, double* r, double** J) const override;
};

// The camera's linear and angular speed against its limits (what the SLAM front end
// tolerates); the camera twist J(q) q̇ depends on the whole state, and the linear limit on the
// camera's distance to the target box (CameraModel::linear_speed_limit_mps).
//   kLimit: hinges max(0, |v| - limit) / sigma_speed, one per part;
//   kTime:  |v| / limit / sigma_camera_time, one per part - the share of the limit used, which
//           is the execution time per unit of planned time where that part binds
//           (time_parameterize), so its sum of squares prefers quick, evenly paced motion.
class CameraSpeedLimitFactor : public Factor {
 public:
  enum class Mode { kLimit, kTime };
  explicit CameraSpeedLimitFactor(std::shared_ptr<const PlanningContext> ctx, Mode mode = Mode::kLimit)
      : Factor(std::move(ctx)), mode_(mode) {}
  const char* name() const override { return mode_ == Mode::kLimit ? "camera_speed" : "camera_time"; }
  int num_residuals() const override { return 2; }
  void evaluate(const double* const* s, double* r, double** J) const override;

 private:
  Mode mode_;
};

// Differential drive: no lateral velocity in the body frame.
class NonholonomicFactor : public Factor {
 public:
  using Factor::Factor;
  PartMask parts() const override { return {true, true, false, false}; }
  const char* name() const override { return "nonholonomic"; }
  int num_residuals() const override { return 1; }
  void evaluate(const double* const* s, double* r, double** J) const override;
};

// Between consecutive states, on the pose increment d = p[i+1] - p[i] itself (the velocity
// states are tied to the poses only softly by the GP prior, so a factor on them alone lets the
// poses slide sideways while the velocities stay small):
//   r0, r1 = d_xy / (dt sigma_step_speed_mps)            path efficiency (0 = off)
//   r2 = (-sin(y_mid) d_x + cos(y_mid) d_y) / (dt sigma_step_nonholonomic_mps)   no sideways step
// with y_mid the mean heading of the two states.
class ChassisStepFactor : public Factor {
 public:
  ChassisStepFactor(std::shared_ptr<const PlanningContext> ctx, double dt_s);
  const char* name() const override { return "chassis_step"; }
  int num_residuals() const override { return 3; }
  int num_states() const override { return 2; }
  PartMask parts() const override { return {true, false, false, false}; }
  void evaluate(const double* const* s, double* r, double** J) const override;

 private:
  double dt_;
};

// Between consecutive states, the steps of the chassis heading and of each arm joint beyond
// what its speed limit allows in dt (the chassis' angular limit, ArmModel::max_joint_speed_radps)
// and beyond max_state_step_rad, the resolution at which checks on the states (the robot out
// of view, spheres clear) still hold between them:
//   r_0 = max(0, |yaw[i+1] - yaw[i]| - min(w_max dt, s_max)) / (dt sigma_step_limit_radps)
//   r_k = max(0, |q_k[i+1] - q_k[i]| - min(v_k dt, s_max)) / (dt sigma_step_limit_radps)
// The velocity states bind the poses only softly (GP prior): without this, the optimiser can
// swing the arm far in one step of a short approach, between whose states the
// camera sees the robot.
class StepLimitFactor : public Factor {
 public:
  StepLimitFactor(std::shared_ptr<const PlanningContext> ctx, double dt_s);
  const char* name() const override { return "step_limits"; }
  int num_residuals() const override { return 1 + kNumJoints; }
  int num_states() const override { return 2; }
  PartMask parts() const override { return {true, false, true, false}; }
  void evaluate(const double* const* s, double* r, double** J) const override;

 private:
  double dt_;
};

// Every sphere against the occupancy map's distance field and the target object's box:
// max(0, r + safety - d) / sigma, one row per sphere (the larger of the two penetrations).
class ObstacleFactor : public Factor {
 public:
  using Factor::Factor;
  PartMask parts() const override { return {true, false, true, false}; }
  const char* name() const override { return "obstacles"; }
  int num_residuals() const override;
  void evaluate(const double* const* s, double* r, double** J) const override;
};

// The floor (z = 0) as a sphere-plane check (FCL): one row per arm sphere (the chassis spheres
// stand on the floor and cannot leave it), max(0, r + floor_safety - z) / sigma_floor, and a
// last row for the camera, max(0, min_camera_height - z) / sigma_floor.
class FloorFactor : public Factor {
 public:
  explicit FloorFactor(std::shared_ptr<const PlanningContext> ctx);
  PartMask parts() const override { return {true, false, true, false}; }
  const char* name() const override { return "floor"; }
  int num_residuals() const override { return static_cast<int>(arm_spheres_.size()) + 1; }
  void evaluate(const double* const* s, double* r, double** J) const override;

 private:
  std::vector<int> arm_spheres_;  // indices into RobotModel::spheres
};

// Optional: the camera's x axis horizontal (authors' extra factor).
class CameraHorizontalFactor : public Factor {
 public:
  using Factor::Factor;
  PartMask parts() const override { return {true, false, true, false}; }
  const char* name() const override { return "camera_horizontal"; }
  int num_residuals() const override { return 1; }
  void evaluate(const double* const* s, double* r, double** J) const override;
};

// FCL adapter: penetration depth of a sphere into the halfspace {x : n·x + d > 0} (the side
// the plane normal points to), or a negative number when they do not touch.
double fcl_sphere_halfspace_penetration(const Eigen::Vector3d& center, double radius,
                                        const Eigen::Vector3d& normal, double offset);

}  // namespace opo
