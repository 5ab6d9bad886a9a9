// The tracker facade: prediction, the structural references, registration against the surfel
// model, the failure tests and the model's upkeep, per frame (docs/tracking.md).
#include "opo/tracking/tracker.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "frame_points.h"
#include "icp.h"
#include "opo/core/geometry.h"
#include "structural.h"
#include "surfel_model.h"

namespace opo {

using tracking::AxisTerm;
using tracking::GreyImage;
using tracking::IcpOutcome;
using tracking::Reference;
using tracking::SourcePoint;

const char* track_failure_name(TrackFailure f) {
  switch (f) {
    case TrackFailure::kNone: return "none";
    case TrackFailure::kTooFewPoints: return "too_few_points";
    case TrackFailure::kLowInlierFraction: return "low_inlier_fraction";
    case TrackFailure::kContradictsMap: return "contradicts_map";
    case TrackFailure::kJump: return "jump";
    case TrackFailure::kDegenerate: return "degenerate";
  }
  return "?";
}

const char* track_status_name(TrackStatus s) {
  switch (s) {
    case TrackStatus::kInitialised: return "initialised";
    case TrackStatus::kTracked: return "tracked";
    case TrackStatus::kOdometryOnly: return "odometry_only";
    case TrackStatus::kFallback: return "fallback";
  }
  return "?";
}

namespace {

double rotation_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return rotation_angle_between(a.linear(), b.linear()) * 180.0 / M_PI;
}

}  // namespace

struct Tracker::Impl {
  explicit Impl(const TrackerConfig& c) : cfg(c), model(c), structure(c) {}

  TrackerConfig cfg;
  tracking::SurfelModel model;
  tracking::StructuralReference structure;
  int frames = 0, fallbacks = 0, odometry_only = 0, manhattan_frames = 0, wall_position_frames = 0;
  std::optional<Eigen::Isometry3d> last_T, prev_T, last_odom;
  double last_t = 0, prev_t = 0;

  // This frame's input, set by track().
  struct Frame {
    const RgbdFrame& rgbd;
    const PinholeCamera& K;
    const std::optional<Eigen::Isometry3d>& odom;
    std::vector<SourcePoint> src;  // the ICP's points, every level
    int finest_mask = 0;
  };

  void commit(const Frame& f, const Eigen::Isometry3d& T) {
    prev_T = last_T;
    prev_t = last_t;
    last_T = T;
    last_t = f.rgbd.timestamp_s;
    if (f.odom) last_odom = *f.odom;
  }

  TrackResult fall_back(const Frame& f, TrackResult res, const Eigen::Isometry3d& T, TrackFailure kind, std::string why) {
    res.status = TrackStatus::kFallback;
    res.failure = std::move(why);
    res.failure_kind = kind;
    res.T_world_camera = T;
    ++fallbacks;
    commit(f, T);
    return res;
  }

  void fuse(const Frame& f, const Eigen::Isometry3d& T) {
    const TrackerConfig& c = cfg;
    model.fuse(tracking::sample_points(f.rgbd, f.K, c.fusion_stride, c.normal_baseline_px, c.min_range_m, c.max_range_m, {}), T);
  }

  TrackResult first_frame(const Frame& f, TrackResult res, const std::optional<Eigen::Isometry3d>& initial) {
    const Eigen::Isometry3d T0 = initial ? *initial : f.odom ? *f.odom : Eigen::Isometry3d::Identity();
    res.T_world_camera = res.T_predicted = T0;
    if (res.valid_points < cfg.min_valid_points)
      return fall_back(f, res, T0, TrackFailure::kTooFewPoints, "too few valid depth points to start the model (" + std::to_string(res.valid_points) + ")");
    res.status = TrackStatus::kInitialised;
    fuse(f, T0);
    structure.set_axes(f.src, T0, f.finest_mask, f.rgbd, f.K);
    commit(f, T0);
    return res;
  }

  // The odometry's motion since the last frame applied to the last estimate, or the constant
  // velocity model scaled by the frame interval.
  Eigen::Isometry3d predict(const Frame& f) const {
    Eigen::Isometry3d pred = *last_T;
    if (f.odom && last_odom) {
      pred = *last_T * (last_odom->inverse() * *f.odom);
    } else if (prev_T) {
      const Eigen::Isometry3d d = prev_T->inverse() * *last_T;
      const double dt_prev = last_t - prev_t, dt = f.rgbd.timestamp_s - last_t;
      const double s = dt_prev > 1e-6 && dt > 0 ? std::clamp(dt / dt_prev, 0.0, 3.0) : 1.0;
      Eigen::Isometry3d ds = Eigen::Isometry3d::Identity();
      ds.linear() = so3_exp(s * so3_log(d.linear()));
      ds.translation() = s * d.translation();
      pred = *last_T * ds;
    }
    return pred;
  }

  // Why an ICP result at o.T is not accepted (empty when it is).
  std::string rejection(const Frame& f, const IcpOutcome& o, const Reference& ref, const Eigen::Isometry3d& pred,
                        double frac, TrackFailure* kind) const {
    const TrackerConfig& c = cfg;
    const bool prior = f.odom && last_odom;
    const double jump_m = (o.T.translation() - pred.translation()).norm();
    const double jump_deg = rotation_deg(o.T, pred);
    const double violation = prior ? 0.0 : model.free_space_violation(f.src, ref, pred, o.T, f.finest_mask);
    if (frac < c.min_inlier_fraction) {
      *kind = TrackFailure::kLowInlierFraction;
      return "only " + std::to_string(static_cast<int>(100 * frac)) + "% of the points match the model (diverged or no overlap)";
    }
    if (violation > c.max_free_space_violation) {
      *kind = TrackFailure::kContradictsMap;
      return std::to_string(static_cast<int>(100 * violation)) +
             "% of the points lie in front of the model's surfaces (the frame contradicts the map)";
    }
    if (jump_m > c.max_jump_m || jump_deg > c.max_jump_deg) {
      *kind = TrackFailure::kJump;
      return "jump from the prediction too large (" + std::to_string(jump_m) + " m, " + std::to_string(jump_deg) + " deg)";
    }
    if (o.min_eig < c.min_hessian_eigen && !prior) {
      *kind = TrackFailure::kDegenerate;
      return "degenerate geometry (smallest eigenvalue " + std::to_string(o.min_eig) + ")";
    }
    *kind = TrackFailure::kNone;
    return "";
  }

  // Registers the frame from the prediction (and, without odometry, also from "no motion": the
  // constant velocity may be wrong). On failure, *failure says why and *low_overlap_only whether
  // the first attempt failed only the inlier test.
  void register_frame(const Frame& f, const Eigen::Isometry3d& pred, const Reference& ref, double manhattan_sigma,
                      TrackResult* res, std::string* failure, TrackFailure* failure_kind, bool* low_overlap_only) const {
    const TrackerConfig& c = cfg;
    const GreyImage grey = c.photometric_weight > 0 ? tracking::grey_image(f.rgbd, c.photometric_blur_px) : GreyImage();
    std::vector<Eigen::Isometry3d> starts = {pred};
    if (!(f.odom && last_odom) && prev_T) starts.push_back(*last_T);
    for (const Eigen::Isometry3d& start : starts) {
      const IcpOutcome o = tracking::icp(c, f.src, ref, pred, start, grey, f.K, f.rgbd.depth, f.odom && last_odom ? &pred : nullptr,
                                         res->manhattan_normals > 0 ? &res->manhattan_offset_rad : nullptr, manhattan_sigma);
      res->iterations += o.iterations;
      const double frac = static_cast<double>(o.inliers) / std::max(1, res->valid_points);
      TrackFailure kind = TrackFailure::kNone;
      const std::string why = rejection(f, o, ref, pred, frac, &kind);
      if (why.empty()) {
        res->status = TrackStatus::kTracked;
        res->T_world_camera = o.T;
        res->inliers = o.inliers;
        res->inlier_fraction = frac;
        res->rmse_m = o.rmse;
        res->min_eigenvalue = o.min_eig;
        const double sigma = 0.01;
        res->information = o.H / (sigma * sigma);
        res->failure.clear();
        break;
      }
      if (failure->empty()) {
        *low_overlap_only = frac < c.min_inlier_fraction;
        *failure = why;
        *failure_kind = kind;
        res->inliers = o.inliers;
        res->inlier_fraction = frac;
      }
    }
  }

  TrackResult track(Frame& f, const std::optional<Eigen::Isometry3d>& initial) {
    const TrackerConfig& c = cfg;
    TrackResult res;
    ++frames;
    for (const auto& s : f.src) res.valid_points += (s.level_mask & f.finest_mask) ? 1 : 0;
    if (!last_T) return first_frame(f, res, initial);
    const Eigen::Isometry3d pred = predict(f);
    res.T_predicted = pred;
    res.T_world_camera = pred;
    if (res.valid_points < c.min_valid_points) {
      std::string why = "too few valid depth points (" + std::to_string(res.valid_points) + " < " + std::to_string(c.min_valid_points) + ")";
      if (!(f.odom && last_odom)) return fall_back(f, res, pred, TrackFailure::kTooFewPoints, std::move(why));
      // Nothing in range to register against (the camera toward open space, or into the
      // sensor's near range): every direction is left to the odometry, and what little is in
      // range is mapped at its pose.
      res.status = TrackStatus::kOdometryOnly;
      res.failure = why + ": placed by the odometry";
      res.failure_kind = TrackFailure::kTooFewPoints;
      ++odometry_only;
      fuse(f, pred);
      commit(f, pred);
      return res;
    }
    // The structural references at the prediction.
    const bool manhattan = c.manhattan_sigma_rad > 0 && f.odom && last_odom && structure.has_axes();
    tracking::StructuralReference::YawMeasurement yaw{c.manhattan_sigma_rad, 0.0};
    if (manhattan) yaw = structure.measure_yaw(f.src, pred, f.finest_mask, f.rgbd, f.K, &res);
    std::vector<AxisTerm> wall_terms;
    if (manhattan && c.manhattan_walls_only && c.manhattan_process_sigma_rad > 0 && c.wall_position)
      wall_terms = structure.measure_walls(f.rgbd, f.K, pred, f.finest_mask, yaw.yaw_err_rad, &res);
    std::string failure;
    TrackFailure failure_kind = TrackFailure::kNone;
    bool low_overlap_only = false;
    const Reference ref = model.render(f.K, pred);
    register_frame(f, pred, ref, yaw.sigma_rad, &res, &failure, &failure_kind, &low_overlap_only);
    if (res.status != TrackStatus::kTracked) {
      if (!(low_overlap_only && f.odom && last_odom &&
            model.free_space_violation(f.src, ref, pred, pred, f.finest_mask) <= c.max_free_space_violation))
        return fall_back(f, res, pred, failure_kind, failure);
      res.status = TrackStatus::kOdometryOnly;  // new ground: fused and mapped at the odometry's pose
      res.T_world_camera = pred;
      ++odometry_only;
    }
    if (res.status == TrackStatus::kTracked && res.manhattan_normals > 0) ++manhattan_frames;
    if (!wall_terms.empty()) {
      const Eigen::Vector3d shift = tracking::wall_correction(wall_terms, res.T_world_camera, pred);
      res.T_world_camera.translation() += shift;
      res.wall_position_correction_m = shift.head<2>();
      ++wall_position_frames;
    }
    fuse(f, res.T_world_camera);
    if (!structure.has_axes()) structure.set_axes(f.src, res.T_world_camera, f.finest_mask, f.rgbd, f.K);
    commit(f, res.T_world_camera);
    return res;
  }
};

Tracker::Tracker(const TrackerConfig& config) : impl_(std::make_unique<Impl>(config)) {}
Tracker::~Tracker() = default;
std::size_t Tracker::model_size() const { return impl_->model.size(); }
int Tracker::frames() const { return impl_->frames; }
int Tracker::fallbacks() const { return impl_->fallbacks; }
int Tracker::odometry_only() const { return impl_->odometry_only; }
int Tracker::manhattan_frames() const { return impl_->manhattan_frames; }
int Tracker::wall_position_frames() const { return impl_->wall_position_frames; }
const TrackerConfig& Tracker::config() const { return impl_->cfg; }

TrackResult Tracker::track(const RgbdFrame& frame, const PinholeCamera& K, const std::optional<Eigen::Isometry3d>& odom,
                           const std::optional<Eigen::Isometry3d>& initial) {
  const TrackerConfig& c = impl_->cfg;
  Impl::Frame f{frame, K, odom,
                tracking::sample_points(frame, K, c.pixel_stride, c.normal_baseline_px, c.min_range_m, c.max_range_m, c.level_stride),
                1 << (static_cast<int>(c.gate_m.size()) - 1)};
  return impl_->track(f, initial);
}

}  // namespace opo
