// Plan metrics from an evaluator that shares no code with the factors: it samples the
// time-parameterised trajectory (>= 10 points per state interval) and checks each sample with
// the core geometry (projection, frustum planes, box corners) and the robot's kinematics.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "opo/core/plane.h"
#include "opo/planning/distance_field.h"
#include "opo/planning/planner.h"
#include "opo/planning/timing.h"

namespace opo {

struct PlanMetrics {
  int samples = 0;
  // Fraction of samples whose object (ellipsoid and the 8 box corners) is inside the full
  // image and whose ellipsoid box fills at least half the FOV box in its limiting dimension.
  double completeness_rate = 0.0;
  // Fraction of samples where any robot sphere intersects the full camera frustum.
  double self_observation_rate = 0.0;
  // Samples with a sphere inside occupied space (map or object box) or an arm sphere through the
  // floor (z = 0).
  int collision_count = 0;
  // Time of the first colliding sample once the robot is clear of everything (a start that
  // already collides leads out first); < 0: none.
  double first_collision_t_s = -1.0;
  double min_camera_height_m = 0.0;  // lowest camera height over the samples
  double max_camera_speed_mps = 0.0, mean_camera_speed_mps = 0.0;
  double max_camera_angular_speed_radps = 0.0, mean_camera_angular_speed_radps = 0.0;
  double max_camera_accel_mps2 = 0.0, max_camera_angular_accel_radps2 = 0.0;
  double chassis_path_length_m = 0.0;
  double chassis_sideways_m = 0.0;  // Trajectory::chassis_sideways_m
  double execution_time_s = 0.0;
  TimeByLimit time_by_limit_s{};  // where the execution time goes (TimedTrajectory)
  double planning_time_s = 0.0;
  bool joint_limits_ok = true;
  // Per state (sampled at the state itself), for figures.
  std::vector<bool> state_complete, state_self_observed;
  std::vector<double> state_camera_speed_mps;
};

PlanMetrics evaluate_plan(const Kinematics& kin, const Trajectory& traj,
                          const TimedTrajectory& timing, const ObservationTarget& target,
                          const DistanceField* map, double planning_time_s,
                          int samples_per_interval = 10);

// The two phases of a plan (Plan::approach_states): the approach, states [0, approach_states]
// (up to the loop's entry), and the observation loop, states [approach_states, N). Each is
// evaluated on its own, timed as part of the whole; a plan without an approach has only the
// observation phase (has_approach false, approach empty).
enum class PlanPhase { kApproach, kObservation };
const char* plan_phase_name(PlanPhase phase);  // "approach", "observation"
PlanPhase state_phase(const Plan& plan, int state);
struct PlanPhaseMetrics {
  bool has_approach = false;
  PlanMetrics approach, observation;
};
PlanPhaseMetrics evaluate_plan_phases(const Kinematics& kin, const Plan& plan, const ObservationTarget& target,
                                      const DistanceField* map, int samples_per_interval = 10);

// Single-pose checks used by the evaluator (exposed for tests and the simulator).
bool object_completely_in_view(const PinholeCamera& cam, const ImageBox& fov,
                               const Eigen::Isometry3d& T_world_camera,
                               const ObservationTarget& target);
bool sphere_in_frustum(const PinholeCamera& cam, const Eigen::Isometry3d& T_world_camera,
                       const Eigen::Vector3d& center_world, double radius_m);
// The same test against a camera's view volume built once (the four side planes of the full
// image and the housing's near plane, in the camera frame), for many spheres and poses.
struct ViewFrustum {
  explicit ViewFrustum(const PinholeCamera& cam);
  // Whether a sphere given in the camera frame reaches into the view.
  bool touches(const Eigen::Vector3d& center_camera, double radius_m) const;
  std::array<Plane, 4> sides;
};
// An arm sphere reaching below the floor (z = 0).
inline bool sphere_through_floor(const AvoidanceSphere& sphere, const Eigen::Vector3d& center_world) {
  return sphere.on_arm() && center_world.z() < sphere.radius_m;
}
// What a configuration's spheres collide with, as the evaluator counts collisions (the target's
// box, the map's occupied cells, the floor for arm spheres): the deepest, e.g. "sphere 9
// (chassis) 0.12 m into the map"; empty when it is free.
std::string configuration_collision(const Kinematics& kin, const KinematicState& state,
                                    const GravityBox& target_box, const DistanceField* map);

}  // namespace opo
