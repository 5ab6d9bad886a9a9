// Planner configuration: one plain struct with documented defaults, a validator and a YAML
// loader (unknown keys are errors). Sigmas are the residual scales of each factor: a factor's
// whitened residual is (raw value) / sigma, so a smaller sigma means a stiffer factor.
#pragma once

#include <string>

#include "opo/core/config.h"
#include "opo/core/status.h"

namespace opo {

enum class CompletenessMode { kAspectFit, kHinge };
enum class EndMode { kPose, kPoseAndZeroVelocity };
enum class JacobianMode { kAnalytic, kNumeric };

struct PlannerConfig {
  // Trajectory.
  int num_states = 240;                 // N, including the start state
  double initial_radius_scale = 0.85;   // optimised method's initial circle (paper)
  double orbit_radius_scale = 0.95;     // orbiting baseline's circle (paper)
  double min_clearance_m = 0.15;        // chassis footprint to object box, for any circle
  // The optimiser keeps the chassis within the initial loop's outer radius plus this slack
  // (hinge with sigma_loop_bound_m); the approach from the start pose is exempt.
  double loop_bound_slack_m = 0.05;
  double sigma_loop_bound_m = 0.01;
  // The optimised method's observation phase: an arc of the loop from its entry, as long as it
  // takes for every sample of the object box's sides and top to be seen at an incidence of at
  // most coverage_incidence_deg (or, for a sample no state of the loop sees that squarely,
  // within coverage_slack_deg of the best incidence it gets), plus arc_margin_deg (false: once
  // around, like the orbit).
  bool observation_arc = true;
  double coverage_incidence_deg = 60.0;
  double coverage_slack_deg = 10.0;
  double arc_margin_deg = 10.0;
  // Where the initial guess's approach collides with the map (the turn on the spot onto the loop
  // beside an obstacle sweeps the arm through it), the loop's entry moves along the loop by up
  // to this, in 5 degree steps, to the first entry whose approach is free (0 = off).
  double entry_shift_max_deg = 30.0;

  // Object completeness (paper eq. 19).
  CompletenessMode completeness_mode = CompletenessMode::kAspectFit;
  double sigma_completeness_px = 100.0;
  double hinge_fill_ratio = 0.8;        // hinge mode: limiting dimension >= this * FOV box
  double completeness_saturation_px = 1500.0;  // residuals grow only logarithmically beyond this
  // The union of the ellipsoid's box and the object box's corners stays inside the full image.
  double in_image_margin_px = 8.0;
  double sigma_in_image_px = 2.0;
  // Path efficiency: a weak prior on chassis speed, so the loop is no longer than it must be.
  double sigma_chassis_speed_mps = 0.25;
  // Between consecutive states (ChassisStepFactor): the pose increment over dt as a speed,
  // pulled to zero (path efficiency on the poses themselves), and its sideways part
  // (differential drive). 0 = that part off.
  double sigma_step_speed_mps = 0.06;
  double sigma_step_nonholonomic_mps = 0.005;
  // Between consecutive states (StepLimitFactor): heading and joint steps beyond their speed
  // limits over dt or beyond max_state_step_rad, as a speed (0 = off).
  double sigma_step_limit_radps = 0.002;
  double max_state_step_rad = 0.15;

  // Self-observation prevention (paper eq. 21-24): spheres below the bottom FOV plane.
  double self_observation_margin_m = 0.1;  // e_p (paper 0.1, authors' code 0.05)
  double sigma_self_observation_m = 0.005;

  // Camera motion smoothness (paper eq. 25-27): constant-velocity GP prior, Q = Qc * ...
  double qc_chassis = 0.05;   // power spectral density of chassis acceleration (x, y, yaw)
  double qc_arm = 0.05;       // per joint

  // Start / end (paper Fig. 2).
  EndMode end_mode = EndMode::kPose;
  double sigma_end = 0.01;    // m or rad
  // Also fix the start velocity to zero: the robot plans from standstill (opo plan takes no start
  // velocity; in the simulator every plan starts where the last one stopped). Left free, the
  // optimiser buys a smooth-looking jump of the first states with a start velocity the robot
  // does not have, and the arm swings past the camera.
  bool start_at_rest = true;

  // Limits.
  double joint_limit_margin_rad = 0.02;
  double sigma_joint_limit_rad = 0.002;
  double sigma_speed = 0.005;        // m/s or rad/s over a speed limit
  // Motion time: the camera's speed as a share of its limits (CameraSpeedLimitFactor kTime),
  // pulled to zero on every state, so the plan is quick to execute (0 = off). Off: the batch
  // evaluation did not show that it helps (docs/results.md).
  double sigma_camera_time = 0.0;
  double sigma_nonholonomic_mps = 0.002;

  // Obstacles (distance field of the occupancy map) and the target object itself.
  double obstacle_safety_m = 0.1;
  double object_safety_m = 0.1;
  double sigma_obstacle_m = 0.005;
  double map_resolution_m = 0.05;    // distance-field grid
  double floor_clearance_m = 0.08;   // occupied voxels below this height are floor, not obstacles
  // The floor (z = 0; its voxels are not obstacles, above): every arm sphere keeps this margin
  // to it, and the camera - which no sphere covers - stays at least min_camera_height_m above it
  // (a camera looking ~35 degrees down from lower sees the floor nearer than the depth sensor's
  // 0.5 m minimum range); the occupancy map's floor voxels are not obstacles, so nothing else
  // keeps the arm off the floor.
  double floor_safety_m = 0.1;
  double min_camera_height_m = 0.3;
  double sigma_floor_m = 0.001;  // stiffer than the completeness factor can bend

  // Optional: camera x axis horizontal (authors' extra factor).
  bool camera_horizontal = false;
  double sigma_camera_horizontal = 0.05;

  // Solver.
  // The initial loop is already feasible: a few LM steps polish it.
  int max_iterations = 16;
  // When the result still sees the robot or collides (PlanMetrics of the plan), LM continues
  // from it for up to this many more iterations (in rounds of max_iterations), keeping the
  // better of the two (0 = never).
  int repair_iterations = 32;
  // The observation phase counts as complete when at least this share of its states frames the
  // whole object (Plan::complete).
  double complete_view_rate = 0.95;
  // Scale of the completeness factor on states whose direction has no free complete view (a
  // loop bent around obstacles), so it does not outweigh the obstacle and floor hinges there.
  double blocked_view_completeness_weight = 0.1;
  double function_tolerance = 1e-6;
  JacobianMode jacobians = JacobianMode::kAnalytic;

  Status validate() const;
};

void read_config(const yaml::Reader& r, PlannerConfig* c);
void write_config(ConfigWriter& w, const PlannerConfig& c);
// A planner YAML: the planner's keys at the top level, or a config file of the common schema
// (sections slam, planner, active, sim), whose planner section is read.
Result<PlannerConfig> load_planner_config(const std::string& path);
Result<PlannerConfig> parse_planner_config(const std::string& text, const std::string& source);
std::string planner_config_to_yaml(const PlannerConfig& c);

}  // namespace opo
