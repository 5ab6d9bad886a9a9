// Camera tracking (paper §7.1: the object SLAM module outputs the robot's global pose): every
// frame's T_world_camera from
//   1. a prediction — the odometry prior's relative motion applied to the last estimate when the
//      caller has odometry (chassis odometry + exact arm encoders through the robot model), the
//      constant-velocity model otherwise;
//   2. frame-to-model point-to-plane ICP against a surfel model fused from the tracked frames,
//      rendered at the prediction (so the model's size does not matter), coarse to fine with
//      shrinking correspondence gates and Tukey weights;
//   3. a failure test — too few valid depth points, too few inliers after convergence (no
//      overlap / diverged), too large a jump from the prediction, degenerate geometry — that
//      keeps the prediction instead and reports the frame as a fallback: the caller must not fold
//      a fallback frame into its maps (with odometry, a frame with too few points is odometry-only
//      instead, below);
//   4. structural references (with odometry, optional): the walls' directions as a yaw
//      reference and their offsets as an x, y reference (docs/tracking.md).
// Frame-to-model rather than frame-to-frame (OpenCV's RgbdICPOdometry) or kd-tree registration
// (PCL): the model rendered at the prediction gives frame-to-model association in O(pixels)
// with an explicit 3-D gate.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "opo/core/camera.h"
#include "opo/core/config.h"
#include "opo/core/status.h"
#include "opo/perception/rgbd.h"

namespace opo {

struct TrackerConfig {
  double min_range_m = 0.3;
  double max_range_m = 5.0;
  int pixel_stride = 4;            // source points: every 4th pixel and row (finest level)
  double model_voxel_m = 0.02;     // surfel model resolution
  int fusion_stride = 2;           // pixels fused into the model after a tracked frame
  int normal_baseline_px = 6;      // normals from the neighbours this many pixels away
  int reference_downsample = 2;    // model rendered at 1/2 resolution, with a margin
  double reference_margin = 0.25;  // extra image size on each side (fraction) for the rendering
  // Coarse to fine: correspondence gate (m) and source stride per level.
  std::vector<double> gate_m = {0.30, 0.15, 0.07, 0.035};
  std::vector<int> level_stride = {16, 8, 8, 4};
  int iterations_per_level = 10;
  double convergence = 2e-4;       // |update| (rad, m) ending a level
  // Reference pixels (half resolution) searched around the projection, per level.
  std::vector<int> level_search_radius = {5, 5, 5, 5};
  double noise_floor_m = 0.002;     // depth noise model sigma = floor + coeff * z^2 (weights, cut-offs)
  double noise_coeff_per_m = 1.4e-3;
  // Photometric term (frame-to-model): visible model surfels' grey values against the frame's
  // blurred image, brightness offset re-estimated; constrains what planes alone cannot (sliding
  // along a wall or a cabinet's face). 0 disables it.
  double photometric_weight = 1.0;
  double photometric_sigma = 0.03;     // grey levels 0..1
  double photometric_min_gradient = 0.002;  // per pixel
  int photometric_points = 6000;
  int photometric_from_level = 1;
  int photometric_blur_px = 2;
  double photometric_depth_tolerance_m = 0.01;  // + 0.01 z^2: frame depth around the projection vs the surfel
  // Failure tests
  int min_valid_points = 400;        // source points with depth in range at the finest stride
  double min_inlier_fraction = 0.35;  // of the valid source points, inside the finest gate
  // Without odometry: the share of points lying clearly in front of the model's surfaces (in
  // space the map saw free) above which the frame contradicts the map.
  double max_free_space_violation = 0.2;
  double max_jump_m = 0.35;          // estimate vs prediction
  double max_jump_deg = 25.0;
  // Degenerate geometry (a floor or a single wall): smallest eigenvalue of the weighted
  // point-to-plane information per unit weight, rotations about the camera centre (m^2) and
  // translations (1) — the share of normals constraining the weakest direction.
  double min_hessian_eigen = 5e-4;
  // With odometry: directions of the pose whose information per unit weight is below this take
  // the prediction's value (degeneracy-aware ICP), and degenerate geometry is then no failure.
  double degenerate_eigen_with_prior = 0.005;
  // ... and the prediction is a prior with these sigmas per frame in every direction.
  double prior_sigma_m = 0.005;
  double prior_sigma_rad = 0.005;
  int prior_effective_points = 0;  // > 0: cap on the points' information against the prior
  // With odometry from a wheeled base on a flat floor and exact arm encoders (the simulator's
  // robot): the odometry's error is a planar motion of the chassis, so the ICP corrects only the
  // yaw about the world's vertical axis and x, y; height, roll and pitch keep the prediction's.
  // Requires the world's z axis vertical and the first pose exact in those three.
  bool planar_correction = false;
  // Structural yaw (with an odometry prior only; > 0 enables): indoors the walls and most
  // furniture faces share one set of horizontal axes (a Manhattan world). The axes come from the
  // first frame with enough vertical surfaces; in each later frame the vertical planes near them
  // (lines fitted to the points, per axis and 15 cm offset bin) measure the prediction's yaw
  // offset, which pulls the estimate with this sigma per frame, outside the points' information
  // cap. A yaw reference that does not drift where the ICP against a model fused from drifting
  // poses does (after Kim et al., ICRA 2018, "Low-drift visual odometry in structured
  // environments by decoupling rotational and translational motion").
  double manhattan_sigma_rad = 0.0;
  // Planes off the axes by more than twice this are ignored, and a frame's offset larger than
  // this is taken for a bad measurement (faces a little askew: the living room's furniture).
  double manhattan_gate_rad = 0.013;      // 0.75 deg
  double manhattan_max_tilt_rad = 0.17;   // normals within ~10 deg of horizontal
  int manhattan_min_normals = 300;        // points of the planes used, at the finest stride
  // Walls only: a plane measures the yaw only when it bounds the space seen so far - no more than
  // a few of the points of all frames (any surface, up to 7 m) lie beyond it
  // along its normal. A cabinet face, a sofa's back or a car's side has the floor or the room
  // behind it; a wall has nothing. The axes are then taken from walls too.
  bool manhattan_walls_only = false;
  // > 0: the structural yaw is weighed like a scalar Kalman filter instead of with the fixed
  // manhattan_sigma_rad: the estimate's yaw variance grows by this squared per frame (the
  // odometry's yaw noise), a measurement's variance is manhattan_floor_sigma_rad^2 plus
  // manhattan_info_inflation over its lines' slope information (few points or a short piece of
  // wall - one leaving the view - measure a few tenths of a degree off), and the measurement
  // pulls by the gain. A good estimate is not pulled around by a poor measurement, and after a
  // long stretch without walls the first good one takes the yaw back at once.
  double manhattan_process_sigma_rad = 0.0;
  double manhattan_floor_sigma_rad = 0.001;
  double manhattan_info_inflation = 4.0;
  // Structural position (with the structural yaw on, walls only and Kalman-weighted):
  // the walls' offsets are an x, y reference as their directions are the yaw's. Per axis of the
  // room a Kalman filter holds the camera's coordinate and the two walls' (low and high side)
  // with their covariance; a wall enters at the estimate plus its measured offset when first seen
  // (in the look-around at the known start pose for most), and every later measurement updates
  // camera and wall. The camera's variance grows per frame by floor^2; a measurement's variance is manhattan_info_inflation x the
  // offset's (points' scatter / n + lever^2 x the yaw's variance) + wall_position_floor_sigma_m^2.
  // Walls are fitted from points sampled to wall_position_range_m + 0.5 m and kept where their
  // depth on the wall's line is at most wall_position_range_m (no truncated noise), with the line's
  // direction given by the room's axis and the yaw's estimate. The correction is applied after the
  // ICP. A measurement more than the gate from its stored wall is dropped, or replaces the wall
  // when it lies beyond it (the "wall" was a face the space seen had not yet passed).
  bool wall_position = false;
  double wall_position_process_floor_m = 0.001;
  double wall_position_floor_sigma_m = 0.003;
  double wall_position_range_m = 7.0;
  double wall_position_gate_m = 0.15;
  // Model upkeep
  int max_surfel_weight = 30;  // observations after which a surfel is frozen
  // > 0: a point lying within this distance along its ray of a frozen surfel of the same
  // orientation adds no surfel (the surface is modelled; a drifted pose would copy it).
  double mature_guard_m = 0.0;
  Status validate() const;
};
void read_config(const yaml::Reader& r, TrackerConfig* c);
void write_config(ConfigWriter& w, const TrackerConfig& c);

// kOdometryOnly: with an odometry prior, a frame that overlaps the model too little for the ICP
// (new ground: the arm swung to an unseen side) but does not contradict it (few points in the
// model's free space) keeps the odometry's pose and is fused and mapped — otherwise new ground
// would never enter the model and every later frame there would fail too. Likewise a frame with
// too few valid depth points to register (nothing in range: the camera toward open space), whose
// directions are all left to the odometry. Counted separately.
enum class TrackStatus { kInitialised, kTracked, kOdometryOnly, kFallback };
const char* track_status_name(TrackStatus s);

// The failure test a fallback frame failed (kNone when it did not fall back).
enum class TrackFailure { kNone, kTooFewPoints, kLowInlierFraction, kContradictsMap, kJump, kDegenerate };
// none, too_few_points, low_inlier_fraction, contradicts_map, jump, degenerate
const char* track_failure_name(TrackFailure f);

struct TrackResult {
  TrackStatus status = TrackStatus::kFallback;
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_predicted = Eigen::Isometry3d::Identity();
  std::string failure;        // why the frame fell back (empty when tracked)
  TrackFailure failure_kind = TrackFailure::kNone;
  int valid_points = 0;
  int inliers = 0;
  double inlier_fraction = 0.0;
  double rmse_m = 0.0;        // point-to-plane, inliers, finest level
  int iterations = 0;
  double min_eigenvalue = 0.0;  // see TrackerConfig::min_hessian_eigen
  // Structural yaw: the prediction's yaw offset against the reference (rad) and the normals that
  // measured it; 0 normals when the frame had too few (or the option is off).
  double manhattan_offset_rad = 0.0;
  int manhattan_normals = 0;
  // Structural position: walls that measured the prediction's position this frame, and the
  // correction applied (world x, y, m).
  int wall_position_walls = 0;
  Eigen::Vector2d wall_position_correction_m = Eigen::Vector2d::Zero();
  // J^T J / sigma^2 of the twist [w, v] applied on the left, rotating about the camera centre.
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Zero();
  bool ok() const { return status != TrackStatus::kFallback; }
};

// Frame-to-model ICP tracker. Not thread-safe; one per camera.
class Tracker {
 public:
  explicit Tracker(const TrackerConfig& config = TrackerConfig());
  ~Tracker();
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  // The first frame is placed at `initial_T_world_camera` (or at the odometry prior when given,
  // or at the identity) and starts the model. `odometry_T_world_camera` is the odometry's pose of
  // this frame in the odometry's own world frame; only its motion since the previous frame is used.
  TrackResult track(const RgbdFrame& frame, const PinholeCamera& camera,
                    const std::optional<Eigen::Isometry3d>& odometry_T_world_camera = std::nullopt,
                    const std::optional<Eigen::Isometry3d>& initial_T_world_camera = std::nullopt);

  std::size_t model_size() const;
  int frames() const;
  int fallbacks() const;
  int odometry_only() const;
  int manhattan_frames() const;  // frames whose yaw the structural reference measured
  int wall_position_frames() const;  // frames whose position the walls' offsets corrected
  const TrackerConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace opo
