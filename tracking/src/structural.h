// Internal to tracking/: the structural references (docs/tracking.md) - the walls' directions
// as a yaw reference and their offsets as an x, y reference - and their state across frames.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <limits>
#include <optional>
#include <vector>

#include "frame_points.h"
#include "opo/tracking/tracker.h"

namespace opo::tracking {

// Structural yaw from a frame's vertical surfaces. The normals alone are too noisy (a few degrees
// each at 3-5 m; a mean gated around the prediction then stays biased towards it), so the
// points decide: those whose world normal (at T) lies within max_tilt_rad of horizontal and
// within 15 degrees of one of the reference's two horizontal axes are grouped by that axis and
// their offset along it (15 cm bins: one wall, one cabinet face; bins whose lines coincide are
// one plane, whose points are then those near its line), and each group's horizontal line - its
// principal direction, total least squares - measures its rotation against the axis. With
// `walls`, only planes bounding the space seen count. LineFits scattered across their line by more than 1.5x the depth noise (no plane) or
// turned by more than twice manhattan_gate_rad (a face askew) are dropped; the rest are
// combined weighted by points x spread^2 / scatter^2 (the slope's information), those more than
// 0.5 degrees from the weighted median left out.
// A wall's horizontal line in the reference's axes: across = mc + slope (along - ma), where
// "across" is the coordinate along `axis` (0: x, 1: y); side +1: the wall faces +axis (it bounds the
// space on the low side), -1: it faces -axis.
struct WallLine {
  int axis = 0, side = 1;
  double ma = 0, mc = 0, slope = 0;
};
struct StructuralYaw {
  double offset_rad = 0.0;   // rotation of the frame's structure against the reference, at R
  int points = 0;            // in the groups used
  double information = 0.0;  // 1 / rad^2: the slopes' information (independent points), summed
  std::vector<WallLine> walls;  // with the extent: every wall that passed the plane tests
};
// The space seen so far in the reference's axes: per axis the lowest and highest coordinate
// that more than a few points of a frame reach (robust quantiles per frame, extremes over frames).
struct SeenExtent {
  std::array<float, 2> lo{std::numeric_limits<float>::max(), std::numeric_limits<float>::max()};
  std::array<float, 2> hi{std::numeric_limits<float>::lowest(), std::numeric_limits<float>::lowest()};
};
// Widens `e` by the frame's points at T, in the axes at yaw `ref`.
void update_extent(const RgbdFrame& f, const PinholeCamera& K, const Eigen::Isometry3d& T, double ref, double zmin,
                   SeenExtent* e);

StructuralYaw structural_yaw(const std::vector<SourcePoint>& src, const Eigen::Isometry3d& T, int mask, double ref,
                             const TrackerConfig& cfg, const SeenExtent* walls = nullptr);


// A wall's offset along its axis at the camera, from the points near its line whose depth *on
// the line* is at most max_depth, with the line's direction given: the room's axis turned by the
// prediction's yaw error (its estimate yaw_err_rad, variance yaw_var). A short or oblique piece
// of wall fits its own direction badly (the depth noise runs along the rays, not across the
// line), and extrapolated to the camera that error is centimetres; the axis is known to a tenth
// of a degree. Selecting by the line's depth rather than the measured one keeps the noise
// untruncated (a cut on the measured depth drops the far points' positive errors); the points must
// be sampled to beyond max_depth. The window is re-centred on the fitted offset twice. nullopt
// when too few points or too short a piece of wall remain.
struct WallOffset {
  double offset = 0.0;  // m, reference axes, at the camera's along-coordinate
  double var = 0.0;     // m^2: the points' (independent) + the direction's over the lever
  int points = 0;
};
std::optional<WallOffset> wall_offset(const std::vector<SourcePoint>& src, const Eigen::Isometry3d& T, int mask,
                                      double ref, const TrackerConfig& cfg, const WallLine& w, double max_depth,
                                      double yaw_err_rad, double yaw_var);

// One room axis's share of the walls' x, y correction.
struct AxisTerm {
  Eigen::Vector3d u;   // world direction of the axis
  double shift = 0;    // the walls' correction of the prediction along u (m)
  double gain = 0;     // its total gain: an error the ICP adds along u is taken back by this share
};

// The structural references' state across frames: the room's axes (the yaw of the walls,
// modulo 90 degrees), the space seen in them, the Kalman-weighted yaw's variance and, per axis,
// a Kalman filter over the camera's coordinate and the two walls' with their covariance (a wall
// first seen after the estimate drifted is correlated with it, so later measurements do not
// pull the wall after the camera).
class StructuralReference {
 public:
  explicit StructuralReference(const TrackerConfig& cfg) : cfg_(cfg) {}
  bool has_axes() const { return axes_.has_value(); }
  // The axes from a frame at T: the peak of its vertical normals' directions (modulo 90
  // degrees), when enough of them agree; nothing when the structural yaw is off or set.
  void set_axes(const std::vector<SourcePoint>& src, const Eigen::Isometry3d& T, int mask, const RgbdFrame& frame,
                const PinholeCamera& K);
  // The prediction's yaw against the axes: fills res's manhattan fields when measured, and
  // returns the sigma the ICP pulls the yaw with (fixed, or from the Kalman gain) and the Kalman
  // estimate of the prediction's yaw error.
  struct YawMeasurement {
    double sigma_rad = 0.0;
    double yaw_err_rad = 0.0;
  };
  YawMeasurement measure_yaw(const std::vector<SourcePoint>& src, const Eigen::Isometry3d& pred, int mask,
                             const RgbdFrame& frame, const PinholeCamera& K, TrackResult* res);
  // The walls' offsets at the prediction against the stored walls: per axis with walls, the
  // correction (res->wall_position_walls counts the walls).
  std::vector<AxisTerm> measure_walls(const RgbdFrame& frame, const PinholeCamera& K, const Eigen::Isometry3d& pred,
                                      int mask, double yaw_err_rad, TrackResult* res);

 private:
  struct WallFilter {
    Eigen::Vector3d x = Eigen::Vector3d::Zero();  // camera, wall facing +axis, wall facing -axis
    Eigen::Matrix3d P = Eigen::Matrix3d::Zero();
    std::array<bool, 3> has{true, false, false};
  };
  // One wall's offset into its axis's filter; false when gated out or only just stored.
  bool update_wall(const WallLine& w, const WallOffset& o, double t_ref, double* keep);

  TrackerConfig cfg_;
  std::optional<double> axes_;  // world yaw of the structure's axes, modulo 90 degrees
  SeenExtent seen_;             // walls only: the space seen, in the axes
  double yaw_var_ = 0.0;        // Kalman weighting: the estimate's yaw variance (rad^2)
  std::array<WallFilter, 2> wall_filter_;
};

// The walls' correction of the estimate T_est, which the ICP moved from the prediction.
Eigen::Vector3d wall_correction(const std::vector<AxisTerm>& terms, const Eigen::Isometry3d& T_est,
                                const Eigen::Isometry3d& pred);

}  // namespace opo::tracking
