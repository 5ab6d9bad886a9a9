// Observation pose optimizer (paper §3-6) and the orbiting baseline (paper §7.2).
#pragma once

#include <Eigen/Core>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "opo/core/box.h"
#include "opo/core/ellipsoid.h"
#include "opo/planning/distance_field.h"
#include "opo/planning/planner_config.h"
#include "opo/planning/trajectory.h"
#include "opo/robot/kinematics.h"

namespace opo {

struct ObservationTarget {
  GravityBox box;       // gravity-aligned object box
  Ellipsoid ellipsoid;  // the object model the camera must see completely
  // From a box alone: the ellipsoid with semi-axes = ellipsoid_scale * half extents. 1 is the
  // inscribed ellipsoid (what a quadric fitted to the object's surface resembles); sqrt(3)
  // passes through the corners and contains the box.
  static ObservationTarget from_box(const GravityBox& box, double ellipsoid_scale = 1.0);
};

enum class PlanMethod { kOpo, kOrbit };
const char* plan_method_name(PlanMethod m);

struct PlanRequest {
  ObservationTarget target;
  // Robot's current chassis pose (x, y, yaw); nullopt = start on the circle's south point.
  std::optional<Eigen::Vector3d> start_pose;
  std::optional<JointVector> start_joints;  // nullopt = the look-at posture of the circle
  std::shared_ptr<const DistanceField> map;  // may be null
};

struct SolverSummary {
  bool ran = false;
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  std::map<std::string, double> initial_factor_cost;
  std::map<std::string, double> final_factor_cost;
  double time_s = 0.0;
  std::string termination;
  std::string jacobians;  // analytic | numeric
  // One line; when LM stopped without converging it names the factor that holds the most of
  // the remaining cost (what keeps it from converging).
  std::string brief_report() const;
  // The factor with the largest share of final_factor_cost, and that share (empty: no cost).
  std::pair<std::string, double> dominant_final_factor() const;
};

// Whether a complete view of the object exists around it, direction by direction: the planner's
// answer when its observation phase is not complete. Each of `directions` azimuths about the
// object's centre is scanned outward from the footprint's clearance to max_radius_m with the
// loop's arm posture.
struct ViewFeasibility {
  int directions = 0;
  int blocked = 0;      // some pose frames the whole object, but the map blocks or hides every one
  int unframed = 0;     // no pose up to max_radius_m frames it (too tall or too large for the FOV)
  double max_radius_m = 0.0;
  bool infeasible() const { return blocked + unframed > 0; }
};

struct Plan {
  PlanMethod method = PlanMethod::kOpo;
  Trajectory trajectory;
  double circle_radius_m = 0.0;  // radius of the (initial) circle
  // Phases: states [0, approach_states) approach the loop from the start; the rest observe.
  int approach_states = 0;
  // The approach's path search had to cross cells where the chassis does not clear the map
  // (e.g. a start inside an obstacle's safety margin).
  bool approach_crosses_blocked = false;
  // The start configuration already collides (configuration_collision: which sphere, with what,
  // how deep); empty when it is free. No plan from it is collision-free; this one leads out.
  std::string start_collision;
  // The optimised trajectory still collided with the map after LM and its repair rounds: the plan
  // ends a few states before the first collision (the robot does not drive into what it has
  // mapped), is incomplete, and says where here. Empty: it runs as optimised.
  std::string cut_short;
  SolverSummary solver;
  double planning_time_s = 0.0;
  // The observation phase's share of states that frame the whole object; it is complete at
  // PlannerConfig::complete_view_rate. An incomplete plan says why in incomplete_reason (the
  // directions from which no free pose frames the object, or that the optimiser fell short) and
  // is still the plan that frames the most the optimiser found.
  double observation_complete_rate = 0.0;
  bool complete = false;
  std::string incomplete_reason;
  ViewFeasibility feasibility;  // scanned for an incomplete optimised plan only
};

// Shrunk-FOV circle radius of the paper: R = ((l + w) / 4) / sin(theta_x / 2).
double paper_circle_radius(const RobotModel& robot, const GravityBox& box);

// Arm joints that point the camera at `target_world` from the chassis pose (x, y, yaw), camera
// x axis kept horizontal, starting from `seed` (damped least squares, joint limits respected).
// Optionally also wishes the camera at (forward x, lateral y, height z) in the chassis frame (a
// NaN coordinate is free). Reports the remaining aim error (0 = exactly aimed) in residual_norm
// when given.
JointVector look_at_joints(const Kinematics& kin, const Eigen::Vector3d& base_pose,
                           const Eigen::Vector3d& target_world, const JointVector& seed,
                           const Eigen::Vector3d* camera_in_base = nullptr,
                           double* residual_norm = nullptr);

// The residuals look_at_joints minimises at joints q: the target's normalised image coordinates
// (x / z, y / z; ten times steeper at depths under 5 cm), the height of the camera's x axis, and
// 0.3 x the camera position's offset from camera_in_base (its finite coordinates; zero rows
// without it). With J, also their analytic Jacobian with respect to q.
Eigen::Matrix<double, 6, 1> look_at_residual(const Kinematics& kin, const Eigen::Vector3d& base_pose,
                                             const Eigen::Vector3d& target_world, const JointVector& q,
                                             const Eigen::Vector3d* camera_in_base,
                                             Eigen::Matrix<double, 6, kNumJoints>* J);

// Plans an observation trajectory. Infeasible requests return kInfeasible; bad input
// kInvalidArgument.
Result<Plan> plan_observation(std::shared_ptr<const Kinematics> kin, const PlanRequest& request,
                              const PlannerConfig& config, PlanMethod method);

}  // namespace opo
