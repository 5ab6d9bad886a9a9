// Initial guess, orbiting baseline and the Ceres solve. The only planning file with Ceres'
// solver headers.
#include "opo/planning/planner.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "opo/core/geometry.h"
#include "opo/core/log.h"
#include "opo/planning/approach_path.h"
#include "opo/planning/factors.h"
#include "opo/planning/plan_metrics.h"
#include "opo/planning/timing.h"

namespace opo {

ObservationTarget ObservationTarget::from_box(const GravityBox& box, double ellipsoid_scale) {
  Ellipsoid e = box.circumscribed_ellipsoid();
  e.radii *= ellipsoid_scale / std::sqrt(3.0);
  return {box, e};
}

const char* plan_method_name(PlanMethod m) { return m == PlanMethod::kOpo ? "opo" : "orbit"; }

std::string SolverSummary::brief_report() const {
  if (!ran) return "not optimised";
  std::ostringstream os;
  os << "LM (" << jacobians << " Jacobians): " << iterations << " iterations, cost "
     << initial_cost << " -> " << final_cost << ", " << time_s * 1e3 << " ms, " << termination;
  const auto [factor, share] = dominant_final_factor();
  if (termination != "CONVERGENCE" && !factor.empty())
    os << " (largest remaining cost: " << factor << ", " << static_cast<int>(std::round(100.0 * share)) << " %)";
  return os.str();
}

std::pair<std::string, double> SolverSummary::dominant_final_factor() const {
  std::pair<std::string, double> best{"", 0.0};
  double total = 0.0;
  for (const auto& [name, cost] : final_factor_cost) {
    total += cost;
    if (cost > best.second) best = {name, cost};
  }
  if (!(total > 0.0)) return {"", 0.0};
  best.second /= total;
  return best;
}

double paper_circle_radius(const RobotModel& robot, const GravityBox& box) {
  const PinholeCamera& cam = robot.camera.intrinsics;
  const double theta_x = 2.0 * std::atan((cam.width - 2.0 * robot.camera.fov_margin_x_px) / (2.0 * cam.fx));
  return ((box.extent.x() + box.extent.y()) / 4.0) / std::sin(theta_x / 2.0);
}

Eigen::Matrix<double, 6, 1> look_at_residual(const Kinematics& kin, const Eigen::Vector3d& base,
                                             const Eigen::Vector3d& target, const JointVector& q,
                                             const Eigen::Vector3d* camera_in_base,
                                             Eigen::Matrix<double, 6, kNumJoints>* J) {
  constexpr double kPositionWeight = 0.3;  // a wish, not a must: the aim matters more
  constexpr double kMinDepthM = 0.05;      // a target behind (or at) the camera: steep residuals
  // The Jacobian from the camera's twist (v, w): with p = R^T (target - t),
  // dp = R^T ([target - t]x w - v).
  RobotConfig c;
  c << base, q;
  const KinematicState ks = kin.compute(c);
  const Eigen::Isometry3d& T = ks.T_world_camera;
  const Eigen::Vector3d d = target - T.translation();
  const Eigen::Vector3d p = T.linear().transpose() * d;
  const bool behind = p.z() < kMinDepthM;
  const double z = behind ? kMinDepthM : p.z(), gain = behind ? 10.0 : 1.0;
  Eigen::Matrix<double, 6, 1> r;
  r << gain * p.x() / z, gain * p.y() / z, T.linear()(2, 0), 0.0, 0.0, 0.0;
  const Eigen::Isometry3d T_world_base = se2_to_se3(base.x(), base.y(), base.z());
  if (camera_in_base) {
    const Eigen::Vector3d cb = T_world_base.inverse() * T.translation();
    for (int k = 0; k < 3; ++k)
      if (std::isfinite((*camera_in_base)[k])) r[3 + k] = kPositionWeight * (cb[k] - (*camera_in_base)[k]);
  }
  if (J) {
    const FrameJacobian Jc = kin.frame_jacobian(ks, kNumJoints, T.translation());
    const Eigen::Matrix<double, 3, kNumJoints> V = Jc.block<3, kNumJoints>(0, 3);
    const Eigen::Matrix<double, 3, kNumJoints> W = Jc.block<3, kNumJoints>(3, 3);
    const Eigen::Matrix<double, 3, kNumJoints> dp = T.linear().transpose() * (skew(d) * W - V);
    for (int k = 0; k < 2; ++k)
      J->row(k) = behind ? ((gain / z) * dp.row(k)).eval()
                         : ((dp.row(k) * p.z() - p[k] * dp.row(2)) / (p.z() * p.z())).eval();
    const Eigen::Vector3d x_axis = T.linear().col(0);
    J->row(2) = x_axis.y() * W.row(0) - x_axis.x() * W.row(1);  // (w x x_axis).z
    J->bottomRows<3>().setZero();
    if (camera_in_base) {
      const Eigen::Matrix<double, 3, kNumJoints> dcb = T_world_base.linear().transpose() * V;
      for (int k = 0; k < 3; ++k)
        if (std::isfinite((*camera_in_base)[k])) J->row(3 + k) = kPositionWeight * dcb.row(k);
    }
  }
  return r;
}

JointVector look_at_joints(const Kinematics& kin, const Eigen::Vector3d& base,
                           const Eigen::Vector3d& target, const JointVector& seed,
                           const Eigen::Vector3d* camera_in_base, double* residual_norm) {
  const RobotModel& robot = kin.robot();
  JointVector q = seed;
  constexpr double kReg = 1e-3;  // stay near the seed posture
  for (int it = 0; it < 60; ++it) {
    Eigen::Matrix<double, 6, kNumJoints> J;
    const Eigen::Matrix<double, 6, 1> r = look_at_residual(kin, base, target, q, camera_in_base, &J);
    const Eigen::Matrix<double, kNumJoints, kNumJoints> H =
        J.transpose() * J + kReg * Eigen::Matrix<double, kNumJoints, kNumJoints>::Identity();
    const JointVector step = H.ldlt().solve(-J.transpose() * r - kReg * (q - seed));
    q += step;
    for (int k = 0; k < kNumJoints; ++k) {
      q[k] = std::clamp(q[k], robot.arm.joint_limits[k].lower_rad + 0.03,
                        robot.arm.joint_limits[k].upper_rad - 0.03);
    }
    if (step.norm() < 1e-9) break;
  }
  if (residual_norm) *residual_norm = look_at_residual(kin, base, target, q, camera_in_base, nullptr).head<3>().norm();
  return q;
}

namespace {

using Clock = std::chrono::steady_clock;

// Adapter: one of our factors as a Ceres cost function over the state parts it reads
// (analytic, or central differences over the same residuals for the --jacobians numeric
// reference).
class CeresFactor : public ceres::CostFunction {
 public:
  CeresFactor(std::shared_ptr<const Factor> f, bool numeric)
      : f_(std::move(f)), numeric_(numeric), parts_(f_->parts()) {
    set_num_residuals(f_->num_residuals());
    for (int i = 0; i < f_->num_states(); ++i)
      for (int p = 0; p < 4; ++p)
        if (parts_[p]) mutable_parameter_block_sizes()->push_back(kStatePartSize[p]);
  }
  // Parameter block pointers of the given states, in the order of parameter_block_sizes().
  std::vector<double*> blocks(const std::vector<double*>& states) const {
    std::vector<double*> out;
    for (double* s : states)
      for (int p = 0; p < 4; ++p)
        if (parts_[p]) out.push_back(s + kStatePartOffset[p]);
    return out;
  }

  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    const int ns = f_->num_states(), nr = num_residuals();
    // Assemble full states (undeclared parts are zero: the factor does not read them).
    StateVector full[2];
    int b = 0;
    for (int k = 0; k < ns; ++k) {
      full[k].setZero();
      for (int p = 0; p < 4; ++p)
        if (parts_[p]) {
          std::copy(params[b], params[b] + kStatePartSize[p], full[k].data() + kStatePartOffset[p]);
          ++b;
        }
    }
    const double* sp[2] = {full[0].data(), full[1].data()};
    if (!jacobians) {
      f_->evaluate(sp, residuals, nullptr);
      return true;
    }
    std::vector<double> J(static_cast<std::size_t>(ns) * nr * kStateDim, 0.0);
    double* Jp[2] = {J.data(), ns > 1 ? J.data() + nr * kStateDim : nullptr};
    if (!numeric_) {
      f_->evaluate(sp, residuals, Jp);
    } else {
      f_->evaluate(sp, residuals, nullptr);
      std::vector<double> rp(nr), rm(nr);
      for (int k = 0; k < ns; ++k)
        for (int p = 0; p < 4; ++p) {
          if (!parts_[p]) continue;
          for (int j = kStatePartOffset[p]; j < kStatePartOffset[p] + kStatePartSize[p]; ++j) {
            const double keep = full[k][j];
            const double h = 1e-6 * std::max(1.0, std::abs(keep));
            full[k][j] = keep + h;
            f_->evaluate(sp, rp.data(), nullptr);
            full[k][j] = keep - h;
            f_->evaluate(sp, rm.data(), nullptr);
            full[k][j] = keep;
            for (int i = 0; i < nr; ++i) Jp[k][i * kStateDim + j] = (rp[i] - rm[i]) / (2 * h);
          }
        }
    }
    b = 0;
    for (int k = 0; k < ns; ++k)
      for (int p = 0; p < 4; ++p) {
        if (!parts_[p]) continue;
        if (jacobians[b]) {
          const int w = kStatePartSize[p];
          for (int i = 0; i < nr; ++i)
            for (int j = 0; j < w; ++j)
              jacobians[b][i * w + j] = Jp[k][i * kStateDim + kStatePartOffset[p] + j];
        }
        ++b;
      }
    return true;
  }

 private:
  std::shared_ptr<const Factor> f_;
  bool numeric_;
  PartMask parts_;
};

struct Circle {
  double radius_m;
  JointVector joints;  // look-at posture (identical on every point of the circle by symmetry)
  // Optional loop shape: radius per azimuth (kLoopSamples, azimuth 2*pi*k/kLoopSamples from the
  // object's +x axis); empty = a circle of radius_m.
  std::vector<double> shape;
  double radius_at(double phi) const;
};
constexpr int kLoopSamples = 72;

double Circle::radius_at(double phi) const {
  if (shape.empty()) return radius_m;
  double u = std::fmod(phi / (2 * kPi) * kLoopSamples, double(kLoopSamples));
  if (u < 0) u += kLoopSamples;
  const int i = static_cast<int>(u) % kLoopSamples;
  const double a = u - std::floor(u);
  return (1 - a) * shape[i] + a * shape[(i + 1) % kLoopSamples];
}

JointVector default_posture() {
  JointVector q;
  q << kPi / 2, 0, 0, 0.3, 0, 0, 0;  // authors: camera to the left, ~17 degrees down
  return q;
}

Eigen::Vector3d circle_pose(const GravityBox& box, double R, double phi) {
  return {box.center.x() + R * std::cos(phi), box.center.y() + R * std::sin(phi), phi + kPi / 2};
}

// Whether every robot sphere, with the chassis on the loop at azimuth phi and radius r and the
// arm at q, keeps `safety` from the map's occupied space (no map: free).
bool pose_is_free(const Kinematics& kin, const GravityBox& box, double phi, double r, const JointVector& q,
                  const DistanceField* map, double safety) {
  if (!map || map->empty()) return true;
  RobotConfig c;
  c << circle_pose(box, r, phi), q;
  const KinematicState s = kin.compute(c);
  for (std::size_t k = 0; k < s.sphere_centers_world.size(); ++k)
    if (map->distance(s.sphere_centers_world[k]) <= kin.robot().spheres[k].radius_m + safety) return false;
  return true;
}

// Fraction of circle samples whose chassis spheres are clear of the map.
double circle_clear_fraction(const Kinematics& kin, const GravityBox& box, double R,
                             const JointVector& q, const DistanceField* map, double safety) {
  if (!map || map->empty()) return 1.0;
  int clear = 0;
  constexpr int kSamples = 72;
  for (int i = 0; i < kSamples; ++i) clear += pose_is_free(kin, box, 2 * kPi * i / kSamples, R, q, map, safety);
  return double(clear) / kSamples;
}

// The radius of the observation circle. Orbit: the paper's 0.95 R (ignores height). Opo: the
// paper's 0.85 R, but never closer than the vertical FOV needs for the object's height or than
// the footprint allows.
double circle_radius(const RobotModel& robot, const ObservationTarget& t, const PlannerConfig& cfg,
                     PlanMethod method) {
  const double R_paper = paper_circle_radius(robot, t.box);
  const double footprint = 0.5 * t.box.extent.head<2>().norm() + robot.chassis.footprint_radius_m +
                           cfg.min_clearance_m;
  if (method == PlanMethod::kOrbit) return std::max(cfg.orbit_radius_scale * R_paper, footprint);
  const PinholeCamera& cam = robot.camera.intrinsics;
  const double theta_y = 2.0 * std::atan((cam.height - 2.0 * robot.camera.fov_margin_y_px) / (2.0 * cam.fy));
  const double theta_x = 2.0 * std::atan((cam.width - 2.0 * robot.camera.fov_margin_x_px) / (2.0 * cam.fx));
  // Distance at which the ellipsoid's vertical / horizontal radius fills the shrunk FOV.
  const double r_v = t.ellipsoid.radii.z(), r_h = std::max(t.ellipsoid.radii.x(), t.ellipsoid.radii.y());
  const double d_needed = 0.9 * std::max(r_v / std::sin(theta_y / 2), r_h / std::sin(theta_x / 2));
  return std::max({cfg.initial_radius_scale * R_paper, std::min(d_needed, 1.3 * R_paper), footprint});
}

// The chassis radius (from the box's centre) beyond which a camera at a reachable height sees
// the whole box: vertically, its top and bottom edges on the near face within the shrunk FOV;
// horizontally, the box's half-diagonal within it. A bound for the circle search, not a loop.
double framing_radius(const RobotModel& robot, const GravityBox& box) {
  const PinholeCamera& cam = robot.camera.intrinsics;
  const double tan_y = (cam.height - 2.0 * robot.camera.fov_margin_y_px) / (2.0 * cam.fy);
  const double tan_x = (cam.width - 2.0 * robot.camera.fov_margin_x_px) / (2.0 * cam.fx);
  constexpr double kLowestCameraM = 0.6, kHighestCameraM = 1.3;  // the arm's comfortable range
  const double z_lo = box.center.z() - 0.5 * box.extent.z(), z_hi = box.center.z() + 0.5 * box.extent.z();
  const double h = std::clamp(0.5 * (z_lo + z_hi), kLowestCameraM, kHighestCameraM);
  const double half_diag = 0.5 * box.extent.head<2>().norm();
  const double d_vertical = std::max(z_hi - h, h - z_lo) / tan_y + half_diag;
  const double d_horizontal = half_diag / tan_x + half_diag;
  return std::max(d_vertical, d_horizontal);
}

// A configuration whose camera sees the target completely, sees none of the robot (spheres
// inflated by half the self-observation margin) and, with a map, keeps every sphere clear.
bool good_view(const Kinematics& kin, const ObservationTarget& t, const PlannerConfig& cfg,
               const RobotConfig& c, const DistanceField* map) {
  const RobotModel& robot = kin.robot();
  const PinholeCamera& cam = robot.camera.intrinsics;
  const ImageBox fov = fov_box(cam, robot.camera.fov_margin_x_px, robot.camera.fov_margin_y_px);
  const KinematicState s = kin.compute(c);
  if (!object_completely_in_view(cam, fov, s.T_world_camera, t)) return false;
  const ViewFrustum frustum(cam);
  const Eigen::Isometry3d T_cw = s.T_world_camera.inverse();
  for (std::size_t k = 0; k < robot.spheres.size(); ++k) {
    const double r = robot.spheres[k].radius_m;
    if (frustum.touches(T_cw * s.sphere_centers_world[k], r + 0.5 * cfg.self_observation_margin_m)) {
      return false;
    }
    if (map && !map->empty() && map->distance(s.sphere_centers_world[k]) < r + cfg.obstacle_safety_m) return false;
  }
  return true;
}

// The optimised method's initial circle: for a few arm postures (camera toward the object, above
// the chassis, or leaning out behind it; high or low), the smallest radius from which every
// direction sees the object completely (box corners in the image, ellipsoid filling the FOV
// box at least half) without seeing the robot. Handles tall and flat objects alike because it
// tests the real views. Falls back to the paper's circle when no posture works.
std::optional<Circle> search_initial_circle(const Kinematics& kin, const ObservationTarget& t,
                                            const PlannerConfig& cfg, double R_min, double R_max) {
  constexpr int kAzimuths = 24;
  // Seeds: the authors' posture, and one leaning out away from the object with the wrist
  // folded back (camera behind the chassis, still looking at the object).
  JointVector outward_seed;
  outward_seed << kPi / 2, -0.9, 0, 0.5, 0, 0.5, 0;
  // Each candidate's IK is warm-started from its previous solution (radii change little).
  JointVector warm;
  bool have_warm = false;
  auto feasible = [&](double R, const Eigen::Vector3d& xyz, JointVector* q_out) {
    const Eigen::Vector3d base0 = circle_pose(t.box, R, -kPi / 2);
    double res = 1.0;
    const JointVector& seed =
        have_warm ? warm : (xyz.y() < -0.2 ? outward_seed : default_posture());
    const JointVector q = look_at_joints(kin, base0, t.box.center, seed, &xyz, &res);
    warm = q;
    have_warm = true;
    if (res > 0.02) return false;
    for (int i = 0; i < kAzimuths; ++i) {
      RobotConfig c;
      c << circle_pose(t.box, R, 2 * kPi * i / kAzimuths), q;
      if (!good_view(kin, t, cfg, c, nullptr)) return false;
    }
    *q_out = q;
    return true;
  };
  std::optional<Circle> best;
  // A high camera only pays off for tall objects.
  const std::vector<double> heights =
      t.box.center.z() + 0.5 * t.box.extent.z() > 1.5 ? std::vector<double>{1.0, 1.3} : std::vector<double>{1.0};
  // Camera ahead of the chassis (forward) keeps the chassis out of the view when the camera
  // leans out behind it; NaN leaves the forward offset to the IK.
  const double kFree = std::numeric_limits<double>::quiet_NaN();
  for (double lateral : {0.15, -0.15, -0.35, -0.5, -0.65})
  for (double forward : {kFree, 0.45, 0.6}) {
    if (lateral > 0 && !std::isnan(forward)) continue;
    for (double height : heights) {
      const Eigen::Vector3d xyz(forward, lateral, height);
      have_warm = false;
      // Feasible radii form an interval (too close: corners leave the image; too far: the
      // object no longer fills the FOV box): scan up in 8% steps, then bisect the first step.
      JointVector q, q_hi;
      const double limit = best ? std::min(best->radius_m, R_max) : R_max;
      double lo = R_min, hi = -1.0;
      if (feasible(lo, xyz, &q)) {
        hi = lo;
        q_hi = q;
      } else {
        for (double R = R_min * 1.08; R <= limit; R *= 1.08) {
          if (feasible(R, xyz, &q)) {
            hi = R;
            q_hi = q;
            break;
          }
          lo = R;
        }
        if (hi < 0) {
          log::debug(log::cat("initial circle: camera (forward ", forward, ", lateral ", lateral, ", height ", height,
                              ") infeasible up to R = ", limit, " m"));
          continue;
        }
        for (int it = 0; it < 4; ++it) {
          const double mid = 0.5 * (lo + hi);
          if (feasible(mid, xyz, &q)) {
            hi = mid;
            q_hi = q;
          } else {
            lo = mid;
          }
        }
      }
      log::debug(log::cat("initial circle: camera (forward ", forward, ", lateral ", lateral, ", height ", height,
                          ") -> R = ", hi, " m"));
      if (!best || hi < best->radius_m) best = Circle{hi, q_hi, {}};
    }
  }
  return best;
}

// Per azimuth, the smallest chassis radius at which the footprint keeps `clearance` from the
// object's box (in the plane): a rounded rectangle around the box, not the circle through its
// corners, so loops may hug the faces of long objects.
std::vector<double> box_clearance_radii(const GravityBox& box, double clearance) {
  std::vector<double> r(kLoopSamples);
  const double far = 0.5 * box.extent.head<2>().norm() + clearance;
  for (int k = 0; k < kLoopSamples; ++k) {
    const double phi = 2 * kPi * k / kLoopSamples;
    const Eigen::Vector3d u(std::cos(phi), std::sin(phi), 0.0);
    double lo = 0.0, hi = far;  // the box is convex: the distance grows along the ray
    for (int it = 0; it < 30; ++it) {
      const double mid = 0.5 * (lo + hi);
      (box.signed_distance(box.center + mid * u) >= clearance ? hi : lo) = mid;
    }
    r[k] = hi;
  }
  return r;
}

// Shapes the loop: per azimuth, the smallest radius (down to r_min) from which the view is
// still complete and free of the robot, with the circle's posture; then a conservative
// smoothing (window maximum, then mean), never closer than r_min. Elongated objects get an
// elongated loop.
void shape_loop(const Kinematics& kin, const ObservationTarget& t, const PlannerConfig& cfg,
                const std::vector<double>& r_min, const DistanceField* map, Circle* circle) {
  auto ok = [&](double phi, double r) {
    RobotConfig c;
    c << circle_pose(t.box, r, phi), circle->joints;
    return good_view(kin, t, cfg, c, map);
  };
  // The circle itself is free (checked by the caller); shrinking stops at obstacles too.
  const double R_far = circle->radius_m;
  std::vector<double> r(kLoopSamples);
  for (int k = 0; k < kLoopSamples; ++k) {
    const double phi = 2 * kPi * k / kLoopSamples;
    double lo = std::min(r_min[k], circle->radius_m), hi = circle->radius_m;
    if (ok(phi, lo)) {
      r[k] = lo;
      continue;
    }
    for (int it = 0; it < 7; ++it) {
      const double mid = 0.5 * (lo + hi);
      (ok(phi, mid) ? hi : lo) = mid;
    }
    r[k] = hi;
  }
  constexpr int kMaxWindow = 1, kMeanWindow = 3;  // samples of 5 degrees
  std::vector<double> m(kLoopSamples), out(kLoopSamples);
  for (int k = 0; k < kLoopSamples; ++k) {
    m[k] = r[k];
    for (int d = -kMaxWindow; d <= kMaxWindow; ++d) m[k] = std::max(m[k], r[(k + d + kLoopSamples) % kLoopSamples]);
  }
  for (int k = 0; k < kLoopSamples; ++k) {
    double sum = 0;
    for (int d = -kMeanWindow; d <= kMeanWindow; ++d) sum += m[(k + d + kLoopSamples) % kLoopSamples];
    out[k] = std::max(r_min[k], std::min(R_far, 1.01 * sum / (2 * kMeanWindow + 1)));
  }
  circle->shape = out;
}

double loop_length(const std::vector<double>& shape) {
  double len = 0;
  for (int k = 0; k < kLoopSamples; ++k) {
    const double a0 = 2 * kPi * k / kLoopSamples, a1 = 2 * kPi * (k + 1) / kLoopSamples;
    const double r0 = shape[k], r1 = shape[(k + 1) % kLoopSamples];
    len += std::hypot(r1 * std::cos(a1) - r0 * std::cos(a0), r1 * std::sin(a1) - r0 * std::sin(a0));
  }
  return len;
}

// The shortest free sector an observation arc is worth driving: 45 degrees.
constexpr int kMinArcSamples = kLoopSamples / 8 + 1;

// The longest run of consecutive free directions (cyclic, counter-clockwise): its first
// direction and its length in directions (kLoopSamples: the whole loop is free).
std::pair<int, int> longest_free_sector(const std::vector<bool>& blocked) {
  const int n = static_cast<int>(blocked.size());
  int best_first = 0, best_len = 0;
  for (int k = 0; k < n; ++k) {
    if (blocked[k] || !blocked[(k + n - 1) % n]) continue;  // runs start after a blocked direction
    int len = 0;
    while (len < n && !blocked[(k + len) % n]) ++len;
    if (len > best_len) best_first = k, best_len = len;
  }
  if (best_len == 0 && std::find(blocked.begin(), blocked.end(), true) == blocked.end()) best_len = n;
  return {best_first, best_len};
}

// Bends the loop around obstacles: every azimuth whose pose on the circle collides with the map
// gets the nearest free radius (inward first, down to r_min, then outward up to 1.3 R); the view
// there may be incomplete, which the optimiser then improves. Azimuths without any free radius
// keep the circle and are marked in `blocked` (the observation phase is then an arc over the
// longest free sector); false when that sector is shorter than kMinArcSamples.
bool bend_loop(const Kinematics& kin, const GravityBox& box, const std::vector<double>& r_min,
               const DistanceField* map, double safety, Circle* circle, std::vector<bool>* blocked_dirs) {
  blocked_dirs->assign(kLoopSamples, false);
  if (!map || map->empty()) return true;
  auto free_at = [&](double phi, double r) { return pose_is_free(kin, box, phi, r, circle->joints, map, safety); };
  std::vector<double> r(kLoopSamples);
  const double R = circle->radius_m;
  for (int k = 0; k < kLoopSamples; ++k) {
    const double phi = 2 * kPi * k / kLoopSamples;
    const double r0 = circle->shape.empty() ? R : circle->shape[k];
    r[k] = -1;
    if (free_at(phi, r0)) {
      r[k] = r0;
      continue;
    }
    for (double x = r0 - 0.05; x >= r_min[k] - 1e-9 && r[k] < 0; x -= 0.05)
      if (free_at(phi, x)) r[k] = x;
    for (double x = r0 + 0.05; x <= 1.3 * R && r[k] < 0; x += 0.05)
      if (free_at(phi, x)) r[k] = x;
    if (r[k] < 0) {  // no free radius: keep the circle (the arc leaves this direction out)
      r[k] = r0;
      (*blocked_dirs)[k] = true;
    }
  }
  // Smooth (mean over 25 degrees) where the smoothed loop stays free.
  std::vector<double> out(kLoopSamples);
  for (int k = 0; k < kLoopSamples; ++k) {
    double sum = 0;
    for (int d = -2; d <= 2; ++d) sum += r[(k + d + kLoopSamples) % kLoopSamples];
    out[k] = free_at(2 * kPi * k / kLoopSamples, sum / 5) ? sum / 5 : r[k];
  }
  circle->shape = out;
  return longest_free_sector(*blocked_dirs).second >= kMinArcSamples;
}

// Where the observation phase starts and how far it goes: `span` > 0 counter-clockwise, driving
// forward; < 0 clockwise, driving backward (the heading stays along the counter-clockwise
// tangent, so the arm's posture keeps the camera on the object).
struct ObservationArc {
  double entry_phi = -kPi / 2;
  double span = 2 * kPi;
};

// The arc over the free sector (first direction, length in directions): entered at the end
// nearer the start azimuth phi_s (inside the sector: the nearer end; behind a blocked sector:
// the end the shorter way round), driven to the other end.
ObservationArc sector_arc(std::pair<int, int> sector, double phi_s) {
  const double step = 2 * kPi / kLoopSamples;
  const double phi_a = step * sector.first, len = step * (sector.second - 1);
  double u = std::fmod(phi_s - phi_a, 2 * kPi);
  if (u < 0) u += 2 * kPi;
  const double to_a = u <= len ? u : 2 * kPi - u, to_b = u <= len ? len - u : u - len;
  return to_a <= to_b ? ObservationArc{phi_a, len} : ObservationArc{phi_a + len, -len};
}

// Azimuth (about the box centre) of the loop's entry: toward the start pose.
double entry_azimuth(const GravityBox& box, const Eigen::Vector3d& start) {
  const Eigen::Vector2d d = start.head<2>() - box.center.head<2>();
  return std::atan2(d.y(), d.x());
}

double path_length(const std::vector<Eigen::Vector2d>& p) {
  double l = 0.0;
  for (std::size_t i = 1; i < p.size(); ++i) l += (p[i] - p[i - 1]).norm();
  return l;
}

// The approach's chassis poses from a path (start ... entry): turn on the spot toward each
// segment, drive it, and at the end turn to the loop's entry heading - what a differential
// drive does. With may_reverse, a segment is driven backward where that turns the chassis less
// (to it, and for the last segment on to the entry heading). Returns n poses spread evenly over
// the time this takes at the chassis limits (the first is the start; the entry itself is the
// loop's first state and not included).
std::vector<Eigen::Vector3d> approach_poses(const RobotModel& robot, const std::vector<Eigen::Vector2d>& path,
                                            const Eigen::Vector3d& start, const Eigen::Vector3d& entry, int n,
                                            bool may_reverse) {
  std::vector<Eigen::Vector3d> key{start};
  constexpr double kMinSegmentM = 0.05;  // shorter segments keep the heading
  for (std::size_t i = 1; i < path.size(); ++i) {
    const Eigen::Vector2d d = path[i] - path[i - 1];
    double heading = key.back().z();
    if (d.norm() > kMinSegmentM) {
      const double forward = heading + wrap_angle(std::atan2(d.y(), d.x()) - heading);
      const double backward = heading + wrap_angle(std::atan2(d.y(), d.x()) + kPi - heading);
      auto turning = [&](double h) {
        return std::abs(h - heading) + (i + 1 == path.size() ? std::abs(wrap_angle(entry.z() - h)) : 0.0);
      };
      heading = may_reverse && turning(backward) < turning(forward) ? backward : forward;
    }
    key.emplace_back(path[i - 1].x(), path[i - 1].y(), heading);
    key.emplace_back(path[i].x(), path[i].y(), heading);
  }
  key.push_back(entry);  // entry.z() is unwrapped near the start's heading by the caller
  key.back().z() = key[key.size() - 2].z() + wrap_angle(entry.z() - key[key.size() - 2].z());
  std::vector<double> t(key.size(), 0.0);
  for (std::size_t i = 1; i < key.size(); ++i)
    t[i] = t[i - 1] + std::max((key[i].head<2>() - key[i - 1].head<2>()).norm() / robot.chassis.max_linear_speed_mps,
                               std::abs(key[i].z() - key[i - 1].z()) / robot.chassis.max_angular_speed_radps);
  std::vector<Eigen::Vector3d> out;
  std::size_t j = 1;
  for (int k = 0; k < n; ++k) {
    const double tk = t.back() * k / n;
    while (j + 1 < t.size() && t[j] < tk) ++j;
    const double span = t[j] - t[j - 1];
    const double a = span > 0 ? std::clamp((tk - t[j - 1]) / span, 0.0, 1.0) : 1.0;
    out.push_back(key[j - 1] + a * (key[j] - key[j - 1]));
  }
  return out;
}

// The loop's configurations: n states from azimuth phi0 over `span` (> 0 counter-clockwise,
// 2 pi: once around, the last state on the first; < 0 clockwise, driven backward; unwrapped:
// the heading continues from phi0 + pi/2), headings along the counter-clockwise path; joint 1
// turns the other way by the heading's deviation from the circle's tangent, so the arm (and the
// camera) keeps the orientation it has on the circle.
std::vector<RobotConfig> loop_configs(const Kinematics& kin, const GravityBox& box, const Circle& circle, double phi0,
                                      double span, int n) {
  auto point = [&](double phi) {
    return Eigen::Vector2d(box.center.head<2>() + circle.radius_at(phi) * Eigen::Vector2d(std::cos(phi), std::sin(phi)));
  };
  const double step = span / (n - 1);
  std::vector<RobotConfig> out;
  out.reserve(n);
  const auto& l1 = kin.robot().arm.joint_limits[0];
  for (int i = 0; i < n; ++i) {
    const double phi = phi0 + step * i;
    // The path's direction by central differences along the shape (beyond the arc's ends too:
    // the shape is periodic).
    const Eigen::Vector2d d = point(phi + std::abs(step)) - point(phi - std::abs(step));
    const double tangent = phi + kPi / 2;
    const double heading = circle.shape.empty() ? tangent
                                                : tangent + wrap_angle(std::atan2(d.y(), d.x()) - tangent);
    RobotConfig c;
    c << point(phi), heading, circle.joints;
    c[3] = std::clamp(c[3] - (heading - tangent), l1.lower_rad + 0.03, l1.upper_rad - 0.03);
    out.push_back(c);
  }
  return out;
}

// The observation phase's arc: from the entry azimuth phi0, counter-clockwise (direction > 0)
// or clockwise (< 0), the shortest stretch of the loop after which every sample of the box's sides and top has been in some
// state's image at an incidence (the angle between the face's normal and the ray to the camera)
// of at most max_incidence, plus the margin, at most once around. A sample that no state of the
// whole loop sees that squarely (the sides of a low object under a camera looking down on it)
// must be seen within `slack` of the best incidence the loop gives it. A camera that frames the
// whole object sees a face at once; going on around brings views of the same faces at other
// angles, and back to the entry only the ones already seen.
double observation_span(const Kinematics& kin, const GravityBox& box, const Circle& circle, double phi0,
                        double direction, double max_incidence, double slack, double margin) {
  constexpr int kStates = 145;  // 2.5 degrees apart
  constexpr int kGrid = 6;      // samples per face side
  const std::vector<RobotConfig> configs =
      loop_configs(kin, box, circle, phi0, direction < 0 ? -2 * kPi : 2 * kPi, kStates);
  std::vector<Eigen::Isometry3d> T_camera_world;
  T_camera_world.reserve(configs.size());
  for (const RobotConfig& c : configs) T_camera_world.push_back(kin.camera_pose(c).inverse());
  const PinholeCamera& cam = kin.robot().camera.intrinsics;
  const Eigen::Matrix3d R = box.rotation();
  int last_needed = 0;
  std::vector<double> incidence(kStates);
  // Faces +-x, +-y, +z of the box's frame: normal axis, sign, and the two in-face axes.
  const int faces[5][4] = {{0, 1, 1, 2}, {0, -1, 1, 2}, {1, 1, 0, 2}, {1, -1, 0, 2}, {2, 1, 0, 1}};
  for (const auto& f : faces) {
    Eigen::Vector3d n_local = Eigen::Vector3d::Zero();
    n_local[f[0]] = f[1];
    const Eigen::Vector3d n = R * n_local;
    for (int a = 0; a < kGrid; ++a)
      for (int b = 0; b < kGrid; ++b) {
        Eigen::Vector3d local = 0.5 * f[1] * box.extent[f[0]] * n_local.cwiseAbs();
        local[f[2]] = ((a + 0.5) / kGrid - 0.5) * box.extent[f[2]];
        local[f[3]] = ((b + 0.5) / kGrid - 0.5) * box.extent[f[3]];
        const Eigen::Vector3d p = box.center + R * local;
        double best = kPi;
        for (int i = 0; i < kStates; ++i) {
          const Eigen::Isometry3d& T = T_camera_world[static_cast<std::size_t>(i)];
          const Eigen::Vector3d p_cam = T * p;
          const Eigen::Vector3d to_camera = -(T.linear().transpose() * p_cam);
          const auto uv = cam.project(p_cam, 0.05);
          incidence[static_cast<std::size_t>(i)] =
              uv && cam.in_image(*uv) ? std::acos(std::clamp(n.dot(to_camera) / to_camera.norm(), -1.0, 1.0)) : kPi;
          best = std::min(best, incidence[static_cast<std::size_t>(i)]);
        }
        if (best >= kPi / 2) continue;  // never in view from the front
        const double limit = std::max(max_incidence, best + slack);
        for (int i = 0; i < kStates; ++i)
          if (incidence[static_cast<std::size_t>(i)] <= limit) {
            last_needed = std::max(last_needed, i);
            break;
          }
      }
  }
  return std::min(2 * kPi, 2 * kPi * last_needed / (kStates - 1) + margin);
}

// Initial trajectory: the approach (when the start is off the loop) and the loop. The
// optimised method's approach follows `approach_path` (start ... entry, found by the path
// search), turning the camera toward the target from the first states on; without one (the
// orbit, obstacle-blind as in the paper) it turns, drives straight and turns onto the loop, the
// arm blending into the loop's posture.
Trajectory initial_trajectory(const Kinematics& kin, const PlanRequest& req, const Circle& circle,
                              const ObservationArc& arc, int N, int* n_approach_out = nullptr,
                              const std::vector<Eigen::Vector2d>* approach_path = nullptr) {
  const GravityBox& box = req.target.box;
  const double R = circle.radius_m;
  const double span = arc.span;
  double phi0 = arc.entry_phi;
  Eigen::Vector3d entry = circle_pose(box, circle.radius_at(phi0), phi0);
  std::vector<RobotConfig> configs;
  // Approach: from the robot's pose to the observation phase's entry (only when it is off it).
  int n_approach = 0;
  if (req.start_pose) {
    Eigen::Vector3d s = *req.start_pose;
    // Unwrap the entry heading to the start heading.
    entry.z() = s.z() + wrap_angle(entry.z() - s.z());
    const double dist = approach_path ? path_length(*approach_path) : (entry.head<2>() - s.head<2>()).norm();
    const double dyaw = std::abs(entry.z() - s.z());
    const JointVector q_start = req.start_joints.value_or(circle.joints);
    const double dq = (q_start - circle.joints).cwiseAbs().maxCoeff();
    if (dist > 0.02 || dyaw > 0.02 || dq > 0.02) {
      const double loop_len = std::abs(span) * R;
      // Enough states for the drive's share of the trajectory, and for the arm and the chassis to
      // turn at kTurnStepRad per state (a short approach with a long turn otherwise makes the
      // ramping completeness factor swing the camera toward the floor).
      constexpr double kTurnStepRad = 0.15;
      const int n_turn_states = static_cast<int>(std::ceil(std::max(dq, dyaw) / kTurnStepRad)) + 4;
      n_approach = std::clamp(std::max(static_cast<int>(std::round(N * dist / (dist + loop_len))) + 3, n_turn_states), 3, N / 3);
      // The approach's states are spread evenly in time; where a turn on the spot (or the arm's)
      // still takes more than kTurnStepRad per state, more states (up to N / 3), so checks on
      // the states hold between them.
      const Eigen::Vector3d entry_wanted = entry;
      auto build = [&](int n) {
        configs.clear();
        entry = entry_wanted;
        // The chassis as a differential drive moves: along the searched path, or (the orbit,
        // obstacle-blind) straight to the entry; blending the heading along the way would slide
        // the chassis sideways.
        const std::vector<Eigen::Vector2d> straight{s.head<2>(), entry.head<2>()};
        const std::vector<Eigen::Vector3d> poses =
            approach_poses(kin.robot(), approach_path ? *approach_path : straight, s, entry, n, approach_path != nullptr);
        entry.z() = poses.size() > 1 ? poses.back().z() + wrap_angle(entry.z() - poses.back().z()) : entry.z();
        if (approach_path) {
          // The arm: the loop's posture, joint 1 panning the camera toward the target (the loop
          // sees the centre 90 degrees left of the tangent heading), reached from the start joints
          // as fast as 0.15 rad per state allows, then into the loop's own posture over the last
          // quarter. The wanted pan is unwrapped along the approach (it follows the bearing
          // continuously) and clamped to +-90 degrees of the loop's posture: panned further, to a
          // target behind the chassis, the camera looks across the robot's own body.
          constexpr double kJointStepRad = 0.15;
          constexpr double kMaxPanRad = kPi / 2;
          const auto& l1 = kin.robot().arm.joint_limits[0];
          const double lo = std::max(l1.lower_rad + 0.03, circle.joints[0] - kMaxPanRad);
          const double hi = std::min(l1.upper_rad - 0.03, circle.joints[0] + kMaxPanRad);
          std::vector<JointVector> look(poses.size(), circle.joints);
          double pan = 0.0;
          for (std::size_t k = 0; k < poses.size(); ++k) {
            const Eigen::Vector2d to = box.center.head<2>() - poses[k].head<2>();
            const double bearing = std::atan2(to.y(), to.x()) - poses[k].z() - kPi / 2;
            pan = k == 0 ? wrap_angle(bearing) : pan + wrap_angle(bearing - pan);
            look[k][0] = std::clamp(circle.joints[0] + pan, lo, hi);
          }
          const int n_turn = std::clamp(static_cast<int>(std::ceil((look.front() - q_start).cwiseAbs().maxCoeff() / kJointStepRad)),
                                        1, std::max(1, n / 2));
          const int n_blend = std::max(1, n / 4);
          for (int i = 0; i < n; ++i) {
            const double a = std::min(1.0, double(i) / n_turn), b = std::clamp(double(i - (n - n_blend)) / n_blend, 0.0, 1.0);
            const double wa = a * a * (3 - 2 * a), wb = b * b * (3 - 2 * b);
            RobotConfig c;
            c.head<3>() = poses[i];
            c.tail<kNumJoints>() = (1 - wb) * ((1 - wa) * q_start + wa * look[i]) + wb * circle.joints;
            configs.push_back(c);
          }
        } else {
          for (int i = 0; i < n; ++i) {
            const double a = double(i) / n;
            const double sm = a * a * (3 - 2 * a);  // smoothstep
            RobotConfig c;
            c.head<3>() = poses[i];
            c.tail<kNumJoints>() = q_start + sm * (circle.joints - q_start);
            configs.push_back(c);
          }
        }
      };
      build(n_approach);
      // (The orbit's obstacle-blind approach keeps the paper's discretisation.)
      for (int round = 0; approach_path && round < 3 && n_approach < N / 3; ++round) {
        double step = 0.0;
        for (std::size_t i = 1; i < configs.size(); ++i)
          step = std::max(step, (configs[i].tail<kConfigDim - 2>() - configs[i - 1].tail<kConfigDim - 2>()).cwiseAbs().maxCoeff());
        if (step <= kTurnStepRad) break;
        n_approach = std::min(N / 3, static_cast<int>(std::ceil(n_approach * step / kTurnStepRad)));
        build(n_approach);
      }
    }
    phi0 = entry.z() - kPi / 2;  // continue the unwrapped heading
  }
  if (n_approach_out) *n_approach_out = n_approach;
  const std::vector<RobotConfig> loop = loop_configs(kin, box, circle, phi0, span, N - n_approach);
  configs.insert(configs.end(), loop.begin(), loop.end());
  Trajectory traj;
  traj.states.resize(configs.size());
  for (std::size_t i = 0; i < configs.size(); ++i) traj.states[i] = make_state(configs[i], RobotConfig::Zero());
  return traj;
}

// Δt so that every interval of the trajectory respects the speed limits, then velocities by
// central differences.
void set_timing(double dt, Trajectory* traj) {
  traj->dt_s = dt;
  const int n = traj->size();
  for (int i = 0; i < n; ++i) {
    const int a = std::max(0, i - 1), b = std::min(n - 1, i + 1);
    const RobotConfig rate =
        (b > a) ? RobotConfig((state_config(traj->states[b]) - state_config(traj->states[a])) / ((b - a) * dt))
                : RobotConfig::Zero();
    traj->states[i] = make_state(state_config(traj->states[i]), rate);
  }
}

double required_dt(const Kinematics& kin, const Trajectory& traj) {
  double dt = 0.05;
  for (int i = 1; i < traj.size(); ++i) {
    dt = std::max(dt, 1.05 * segment_time_s(kin, state_config(traj.states[i - 1]), state_config(traj.states[i]), 4,
                                            nullptr, traj.view_target ? &*traj.view_target : nullptr));
  }
  return dt;
}

Status validate_request(const Kinematics& kin, const PlanRequest& req, const PlannerConfig& cfg) {
  if (Status s = req.target.box.validate(); !s) return s;
  if (Status s = req.target.ellipsoid.validate(); !s) return s;
  if (Status s = cfg.validate(); !s) return s;
  if (req.start_pose) {
    if (!req.start_pose->allFinite()) return Status::invalid_argument("start pose is not finite");
    const Eigen::Vector3d p(req.start_pose->x(), req.start_pose->y(), req.target.box.center.z());
    const double d = req.target.box.signed_distance(
        Eigen::Vector3d(p.x(), p.y(), std::clamp(0.15, req.target.box.center.z() - 0.5 * req.target.box.extent.z(),
                                                 req.target.box.center.z() + 0.5 * req.target.box.extent.z())));
    if (d < kin.robot().chassis.footprint_radius_m) {
      std::ostringstream os;
      os << "the start pose (" << req.start_pose->x() << ", " << req.start_pose->y()
         << ") overlaps the object: the chassis footprint (r = "
         << kin.robot().chassis.footprint_radius_m << " m) is " << d
         << " m from the object's box";
      return Status::infeasible(os.str());
    }
  }
  if (req.start_joints) {
    if (!req.start_joints->allFinite()) return Status::invalid_argument("start joints are not finite");
    if (!kin.robot().within_joint_limits(*req.start_joints, 1e-6)) {
      return Status::invalid_argument("start joints are outside the joint limits");
    }
  }
  return Status::ok();
}

}  // namespace

// Share of the observation states (from `first`) whose camera frames the whole object.
double complete_state_rate(const Kinematics& kin, const Trajectory& traj, int first, const ObservationTarget& t) {
  const RobotModel& robot = kin.robot();
  const ImageBox fov = fov_box(robot.camera.intrinsics, robot.camera.fov_margin_x_px, robot.camera.fov_margin_y_px);
  int n = 0, complete = 0;
  for (int i = std::max(0, first); i < traj.size(); ++i, ++n)
    complete += object_completely_in_view(robot.camera.intrinsics, fov, kin.camera_pose(state_config(traj.states[i])), t);
  return n > 0 ? double(complete) / n : 0.0;
}

// Whether the map leaves the lines of sight from the camera to the box's centre and corners
// open: sphere tracing along each, up to the target's own box (the map holds the target too).
bool lines_of_sight_open(const DistanceField& map, const Eigen::Vector3d& camera, const GravityBox& box) {
  const double hit = 0.5 * map.resolution();
  const auto corners = box.corners();
  std::vector<Eigen::Vector3d> targets(corners.begin(), corners.end());
  targets.push_back(box.center);
  for (const Eigen::Vector3d& q : targets) {
    const Eigen::Vector3d to = q - camera;
    const double len = to.norm();
    const Eigen::Vector3d u = to / std::max(len, 1e-9);
    for (double s = 0.0; s < len;) {
      const Eigen::Vector3d p = camera + s * u;
      if (box.signed_distance(p) < map.resolution()) break;  // reached the object
      const double d = map.distance(p);
      if (d < hit) return false;
      s += std::max(d, hit);
    }
  }
  return true;
}

// Direction by direction, whether some pose with the loop's posture frames the whole object
// without seeing the robot (ViewFeasibility), and whether the map leaves one of those free and
// in sight of the object.
ViewFeasibility scan_view_feasibility(const Kinematics& kin, const ObservationTarget& t, const PlannerConfig& cfg,
                                      const std::vector<double>& r_min, double max_radius, const JointVector& joints,
                                      const DistanceField* map, std::vector<bool>* no_view = nullptr) {
  if (no_view) no_view->assign(kLoopSamples, false);
  constexpr int kRadii = 40;
  ViewFeasibility f;
  f.directions = kLoopSamples;
  f.max_radius_m = max_radius;
  for (int k = 0; k < kLoopSamples; ++k) {
    const double phi = 2 * kPi * k / kLoopSamples;
    const double step = std::max(0.05, (max_radius - r_min[k]) / kRadii);
    bool framed = false, free = false;
    for (double r = r_min[k]; r <= max_radius + 1e-9 && !free; r += step) {
      RobotConfig c;
      c << circle_pose(t.box, r, phi), joints;
      if (!good_view(kin, t, cfg, c, nullptr)) continue;
      framed = true;
      free = !map || map->empty() ||
             (good_view(kin, t, cfg, c, map) && lines_of_sight_open(*map, kin.camera_pose(c).translation(), t.box));
    }
    f.unframed += !framed;
    f.blocked += framed && !free;
    if (no_view) (*no_view)[k] = !free;
  }
  return f;
}

std::string incomplete_reason(const Plan& plan, const PlannerConfig& cfg, const GravityBox& box) {
  std::ostringstream os;
  os.precision(3);
  if (!plan.cut_short.empty()) os << plan.cut_short << "; ";
  os << "the observation phase frames the whole object in " << 100.0 * plan.observation_complete_rate
     << " % of its states (complete: " << 100.0 * cfg.complete_view_rate << " %): ";
  const ViewFeasibility& f = plan.feasibility;
  if (plan.method == PlanMethod::kOrbit) {
    os << "the orbiting baseline keeps its circle and posture";
  } else if (f.infeasible()) {
    if (f.blocked > 0) os << "from " << f.blocked << " of " << f.directions << " directions the map blocks or hides every pose that frames it";
    if (f.blocked > 0 && f.unframed > 0) os << ", and ";
    if (f.unframed > 0)
      os << "from " << f.unframed << " of " << f.directions << " directions no pose within " << f.max_radius_m
         << " m of its centre frames it (" << box.extent.x() << " x " << box.extent.y() << " x " << box.extent.z() << " m)";
  } else {
    os << "a complete view exists from every direction, but the optimiser did not reach it (" << plan.solver.brief_report() << ")";
  }
  return os.str();
}

Result<Plan> plan_observation(std::shared_ptr<const Kinematics> kin, const PlanRequest& req,
                              const PlannerConfig& cfg, PlanMethod method) {
  const auto t_begin = Clock::now();
  if (Status s = validate_request(*kin, req, cfg); !s) return s;
  const RobotModel& robot = kin->robot();
  const GravityBox& box = req.target.box;

  // Circle: radius, then the look-at posture, then free space; grow the radius while blocked.
  auto make_circle = [&](PlanMethod m, double R0) -> Result<Circle> {
    for (double scale = 1.0; scale <= 1.61; scale += 0.1) {
      Circle c{R0 * scale, {}, {}};
      const Eigen::Vector3d base = circle_pose(box, c.radius_m, -kPi / 2);
      c.joints = look_at_joints(*kin, base, box.center, default_posture(), nullptr, nullptr);
      if (circle_clear_fraction(*kin, box, c.radius_m, c.joints, req.map.get(), 0.0) >= 0.999 ||
          m == PlanMethod::kOrbit) {
        if (scale > 1.0) log::info(log::cat("circle blocked at R = ", R0, " m; using ", c.radius_m, " m"));
        return c;
      }
    }
    std::ostringstream os;
    os << "no free space for a circle around the object: every radius from " << R0 << " to "
       << 1.6 * R0 << " m collides with the map";
    return Status::infeasible(os.str());
  };
  // Both circles are computed for either method: they share N and Δt.
  Result<Circle> opo_circle = Status::internal("unset");
  bool bent_loop = false;  // the map blocks the loop's shape somewhere; it bends around obstacles
  std::vector<bool> blocked_dirs(kLoopSamples, false);  // directions without any free radius
  // Per azimuth: no closer than the footprint's clearance from the box's faces.
  const std::vector<double> r_min = box_clearance_radii(box, robot.chassis.footprint_radius_m + cfg.object_safety_m);
  {
    const double R_paper = paper_circle_radius(robot, box);
    const double R_min = 0.5 * box.extent.head<2>().norm() + robot.chassis.footprint_radius_m +
                         cfg.object_safety_m;
    auto searched = search_initial_circle(*kin, req.target, cfg,
                                          std::max(R_min, cfg.initial_radius_scale * R_paper),
                                          std::max({R_min, 2.5 * R_paper, 1.2 * framing_radius(robot, box)}));
    // The loop is not held to the orbit's length: shrinking it below the nearest complete views
    // would trade completeness for path.
    auto loop_is_free = [&](const Circle& c) {
      for (int k = 0; k < kLoopSamples; ++k) {
        const double phi = 2 * kPi * k / kLoopSamples;
        if (!pose_is_free(*kin, box, phi, c.radius_at(phi), c.joints, req.map.get(), cfg.obstacle_safety_m))
          return false;
      }
      return true;
    };
    if (searched) {
      Circle loop = *searched;
      // Shape (per azimuth the smallest radius with a complete, collision-free view), then bend
      // what is still blocked around the obstacles.
      shape_loop(*kin, req.target, cfg, r_min, req.map.get(), &loop);
      loop.radius_m = *std::max_element(loop.shape.begin(), loop.shape.end());
      log::debug(log::cat("loop: searched R = ", searched->radius_m, " m, shaped length ", loop_length(loop.shape), " m, R ",
                          *std::min_element(loop.shape.begin(), loop.shape.end()), " .. ", loop.radius_m, " m"));
      if (loop_is_free(loop)) {
        opo_circle = loop;
      } else if (bend_loop(*kin, box, r_min, req.map.get(), cfg.obstacle_safety_m, &loop, &blocked_dirs)) {
        bent_loop = true;
        log::info(log::cat("no free loop around the object; it bends around obstacles (R <= ", loop.radius_m, " m)"));
        opo_circle = loop;
      } else {
        opo_circle = Status::infeasible(
            "no free space for a loop around the object: no free sector of 45 degrees around it");
      }
    } else {
      // No posture sees the object completely from a circle: the paper's circle, grown while
      // blocked, or bent around obstacles.
      opo_circle = make_circle(PlanMethod::kOpo, circle_radius(robot, req.target, cfg, PlanMethod::kOpo));
      if (!opo_circle) {
        Circle bent;
        bent.radius_m = circle_radius(robot, req.target, cfg, PlanMethod::kOpo);
        bent.joints = look_at_joints(*kin, circle_pose(box, bent.radius_m, -kPi / 2), box.center, default_posture(),
                                     nullptr, nullptr);
        if (bend_loop(*kin, box, r_min, req.map.get(), cfg.obstacle_safety_m, &bent, &blocked_dirs)) {
          bent_loop = true;
          log::info(log::cat("no free circle around the object; the loop bends around obstacles (R = ", bent.radius_m, " m)"));
          opo_circle = bent;
        }
      }
    }
  }
  // The orbit ignores obstacles (as in the paper), so it never depends on the opo loop.
  if (!opo_circle && method == PlanMethod::kOpo) return opo_circle.status();
  auto orbit_circle = make_circle(PlanMethod::kOrbit, circle_radius(robot, req.target, cfg, PlanMethod::kOrbit));
  if (!orbit_circle) return orbit_circle.status();

  // The observation phases. The orbit goes once around from the start's azimuth (the paper's
  // baseline). The optimised method's is the arc that covers the object (observation_span), or,
  // where the map leaves no free pose in some directions, an arc over the longest free sector.
  const double phi_start = req.start_pose ? entry_azimuth(box, *req.start_pose) : -kPi / 2;
  const ObservationArc orbit_arc{phi_start, 2 * kPi};
  ObservationArc opo_arc{phi_start, 2 * kPi};
  const std::pair<int, int> free_sector = longest_free_sector(blocked_dirs);
  if (free_sector.second < kLoopSamples) {
    opo_arc = sector_arc(free_sector, phi_start);
    log::info(log::cat("the map leaves no free loop pose in ",
                       std::count(blocked_dirs.begin(), blocked_dirs.end(), true), " of ", kLoopSamples,
                       " directions: the observation phase is an arc of ", std::abs(opo_arc.span) * 180 / kPi,
                       " degrees over the longest free sector, driven ", opo_arc.span > 0 ? "forward" : "backward"));
  }
  // The optimised method's observation arc and approach for an arc's entry: the arc cut to what
  // covers the object (observation_span), the approach a path search from the start to the
  // entry around the map's obstacles and the target (approach_path.h), and the initial guess.
  struct OpoGuess {
    ObservationArc arc;
    bool approach_blocked = false;
    double approach_length_m = 0.0;
    int n_approach = 0;
    Trajectory init;
    int colliding_approach_states = 0;  // of the initial guess's approach, the start excluded
  };
  auto opo_guess = [&](ObservationArc arc) {
    OpoGuess g;
    if (cfg.observation_arc) {
      const double needed =
          observation_span(*kin, box, *opo_circle, arc.entry_phi, arc.span, cfg.coverage_incidence_deg * kPi / 180,
                           cfg.coverage_slack_deg * kPi / 180, cfg.arc_margin_deg * kPi / 180);
      arc.span = std::copysign(std::min(needed, std::abs(arc.span)), arc.span);
    }
    g.arc = arc;
    std::vector<Eigen::Vector2d> approach;
    if (req.start_pose) {
      const Eigen::Vector3d entry = circle_pose(box, opo_circle->radius_at(arc.entry_phi), arc.entry_phi);
      ApproachGridConfig grid;
      grid.chassis_clearance_m = robot.chassis.footprint_radius_m + cfg.obstacle_safety_m;
      // The loop keeps footprint + object safety from the box's faces; half the safety here, so
      // the loop's own entry is not a blocked cell.
      grid.object_clearance_m = robot.chassis.footprint_radius_m + 0.5 * cfg.object_safety_m;
      const ApproachPath path =
          plan_approach_path(req.start_pose->head<2>(), entry.head<2>(), box, req.map.get(), grid);
      approach = path.points;
      g.approach_blocked = path.crosses_blocked;
      g.approach_length_m = path.length_m;
    }
    g.init = initial_trajectory(*kin, req, *opo_circle, arc, cfg.num_states, &g.n_approach,
                                approach.empty() ? nullptr : &approach);
    if (req.map)
      for (int i = 1; i <= std::min(g.n_approach, g.init.size() - 1); ++i)
        g.colliding_approach_states +=
            !configuration_collision(*kin, kin->compute(state_config(g.init.states[i])), box, req.map.get()).empty();
    return g;
  };
  OpoGuess guess;
  if (opo_circle) {
    guess = opo_guess(opo_arc);
    // Where the approach's guess runs the robot into the map (typically the turn on the spot onto
    // the loop next to an obstacle, the arm sweeping through it), the entry moves along the loop:
    // into the free sector from its end, or either way round on a whole loop. The first entry
    // whose approach is free is taken, else the one with the fewest colliding states.
    // Only for the optimised method's own plans: the orbit shares the guess's Δt, and its plans
    // stay what they were, independent of where the opo entry would lie.
    const double step = 2 * kPi / kLoopSamples;
    const int max_shift = method == PlanMethod::kOpo
                              ? static_cast<int>(std::floor(cfg.entry_shift_max_deg * kPi / 180 / step + 1e-9))
                              : 0;
    const bool whole_loop = free_sector.second >= kLoopSamples;
    for (int k = 1; guess.colliding_approach_states > 0 && k <= max_shift; ++k) {
      for (const int side : {1, -1}) {
        if (!whole_loop && side < 0) continue;
        ObservationArc shifted = opo_arc;
        if (whole_loop) {
          shifted.entry_phi += side * k * step;
        } else {  // toward the sector's far end, shortening the arc by as much
          if (std::abs(opo_arc.span) <= (k + kMinArcSamples) * step) continue;
          shifted.entry_phi += std::copysign(k * step, opo_arc.span);
          shifted.span -= std::copysign(k * step, opo_arc.span);
        }
        OpoGuess g = opo_guess(shifted);
        if (g.colliding_approach_states < guess.colliding_approach_states) {
          log::info(log::cat("the approach's guess collides in ", guess.colliding_approach_states,
                             " states; the loop's entry moves ", side * k * step * 180 / kPi,
                             " degrees: ", g.colliding_approach_states));
          guess = std::move(g);
        }
        if (guess.colliding_approach_states == 0) break;
      }
    }
    opo_arc = guess.arc;
    log::debug(log::cat("observation arc: ", opo_arc.span * 180 / kPi, " degrees from azimuth ",
                        opo_arc.entry_phi * 180 / kPi));
    if (guess.approach_blocked)
      log::info(log::cat("the approach path (", guess.approach_length_m,
                         " m) crosses cells where the chassis does not clear the map"));
  }
  const bool approach_blocked = guess.approach_blocked;
  int n_approach_orbit = 0, n_approach_opo = guess.n_approach;
  Trajectory init_orbit = initial_trajectory(*kin, req, *orbit_circle, orbit_arc, cfg.num_states, &n_approach_orbit);
  Trajectory init_opo = opo_circle ? guess.init : init_orbit;
  // Both are timed with the target's distance setting the camera's speed limit.
  init_opo.view_target = box;
  init_orbit.view_target = box;
  // Same N and Δt for both methods; Δt keeps both initial circles within the speed limits.
  const double dt = std::max(required_dt(*kin, init_opo), required_dt(*kin, init_orbit));
  set_timing(dt, &init_opo);
  set_timing(dt, &init_orbit);

  // Execution time of the approach and of the loop (debug log).
  auto phase_times = [&](const Trajectory& t, int n_approach) {
    const TimedTrajectory tt = time_parameterize(*kin, t);
    const double t_approach = tt.t_s[std::max(0, n_approach - 1)];
    std::ostringstream os;
    os << t_approach << " + " << tt.execution_time_s - t_approach << " s (";
    for (int k = 0; k < kNumTimeLimits; ++k)
      os << time_limit_name(TimeLimit(k)) << " " << tt.time_by_limit_s[k] << (k + 1 < kNumTimeLimits ? ", " : ")");
    return os.str();
  };
  const bool debug = log::level() == log::Level::kDebug;

  Plan plan;
  plan.method = method;
  if (req.start_pose) {
    const Trajectory& init = method == PlanMethod::kOrbit ? init_orbit : init_opo;
    plan.start_collision =
        configuration_collision(*kin, kin->compute(state_config(init.states[0])), box, req.map.get());
    if (!plan.start_collision.empty()) log::warn("the start configuration collides: " + plan.start_collision);
  }
  if (method == PlanMethod::kOrbit) {
    plan.trajectory = init_orbit;
    plan.approach_states = n_approach_orbit;
    plan.circle_radius_m = orbit_circle->radius_m;
    if (debug) log::debug("execution, approach + loop: " + phase_times(plan.trajectory, n_approach_orbit));
    plan.observation_complete_rate = complete_state_rate(*kin, plan.trajectory, plan.approach_states, req.target);
    plan.complete = plan.observation_complete_rate >= cfg.complete_view_rate;
    if (!plan.complete) plan.incomplete_reason = incomplete_reason(plan, cfg, box);
    plan.planning_time_s = std::chrono::duration<double>(Clock::now() - t_begin).count();
    return plan;
  }
  plan.circle_radius_m = opo_circle->radius_m;
  plan.approach_states = n_approach_opo;
  plan.approach_crosses_blocked = approach_blocked;

  // ---- factor graph
  auto ctx = std::make_shared<PlanningContext>();
  ctx->kinematics = kin;
  ctx->target = req.target.ellipsoid;
  ctx->target_box = box;
  ctx->fov = fov_box(robot.camera.intrinsics, robot.camera.fov_margin_x_px, robot.camera.fov_margin_y_px);
  ctx->config = cfg;
  ctx->obstacles = req.map;
  ctx->sphere_fixed_in_camera = spheres_fixed_in_camera(*kin);

  // A loop bent around obstacles: the directions from which no free pose frames (and sees) the
  // whole object get a weak completeness factor, which then cannot push the robot into what
  // blocks the view there; the plan reports them (Plan::incomplete_reason).
  const double feasibility_radius = std::max(1.3 * framing_radius(robot, box), 1.3 * opo_circle->radius_m);
  std::vector<bool> no_view;
  if (bent_loop)
    plan.feasibility = scan_view_feasibility(*kin, req.target, cfg, r_min, feasibility_radius, opo_circle->joints,
                                             req.map.get(), &no_view);
  auto completeness_weight = [&](const StateVector& st) {
    if (no_view.empty()) return 1.0;
    const double phi = std::atan2(st[kStatePose + 1] - box.center.y(), st[kStatePose] - box.center.x());
    const int k = static_cast<int>(std::lround(phi / (2 * kPi) * kLoopSamples));
    for (int d = -1; d <= 1; ++d)
      if (no_view[static_cast<std::size_t>(((k + d) % kLoopSamples + kLoopSamples) % kLoopSamples)])
        return cfg.blocked_view_completeness_weight;
    return 1.0;
  };

  Trajectory traj = init_opo;
  const int N = traj.size();
  std::vector<double> loop_bound_m = opo_circle->shape.empty() ? std::vector<double>{opo_circle->radius_m}
                                                               : opo_circle->shape;
  for (double& b : loop_bound_m) b += cfg.loop_bound_slack_m;
  const bool numeric = cfg.jacobians == JacobianMode::kNumeric;
  ceres::Problem::Options popts;
  popts.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  popts.disable_all_safety_checks = true;  // blocks are built by this function, sizes are fixed
  ceres::Problem problem(popts);
  std::vector<std::pair<std::shared_ptr<const Factor>, std::vector<double*>>> factors;
  auto add = [&](std::shared_ptr<const Factor> f, std::vector<double*> states) {
    auto* cf = new CeresFactor(f, numeric);
    problem.AddResidualBlock(cf, nullptr, cf->blocks(states));
    factors.emplace_back(std::move(f), std::move(states));
  };
  for (int i = 0; i < N; ++i) {
    double* s = traj.states[i].data();
    for (int p = 0; p < 4; ++p) problem.AddParameterBlock(s + kStatePartOffset[p], kStatePartSize[p]);
    if (i < n_approach_opo) {
      // Completeness ramps in over the approach's last kCompletenessRampStates states (demanded
      // in full from the first state, it makes the optimiser jerk the arm around; over a long
      // approach, it pulls the arm toward an object still far away to make it fill the view).
      // Until then the initial guess's pan keeps the camera turned to the object.
      constexpr int kCompletenessRampStates = 24;
      const int ramp = std::min(n_approach_opo, kCompletenessRampStates);
      const double a = std::max(0.0, static_cast<double>(i - (n_approach_opo - ramp)) / ramp);
      const double w = a * a * (3 - 2 * a) * completeness_weight(traj.states[i]);
      if (w > 0) add(std::make_shared<ScaledFactor>(std::make_shared<CompletenessFactor>(ctx), w), {s});
    } else if (const double w = completeness_weight(traj.states[i]); w < 1.0) {
      add(std::make_shared<ScaledFactor>(std::make_shared<CompletenessFactor>(ctx), w), {s});
    } else {
      add(std::make_shared<CompletenessFactor>(ctx), {s});
    }
    add(std::make_shared<ChassisSpeedPriorFactor>(ctx), {s});
    add(std::make_shared<SelfObservationFactor>(ctx), {s});
    add(std::make_shared<JointLimitFactor>(ctx), {s});
    add(std::make_shared<SpeedLimitFactor>(ctx), {s});
    add(std::make_shared<CameraSpeedLimitFactor>(ctx), {s});
    if (cfg.sigma_camera_time > 0)
      add(std::make_shared<CameraSpeedLimitFactor>(ctx, CameraSpeedLimitFactor::Mode::kTime), {s});
    add(std::make_shared<NonholonomicFactor>(ctx), {s});
    add(std::make_shared<ObstacleFactor>(ctx), {s});
    add(std::make_shared<FloorFactor>(ctx), {s});
    if (cfg.camera_horizontal) add(std::make_shared<CameraHorizontalFactor>(ctx), {s});
    if (i >= n_approach_opo) add(std::make_shared<LoopBoundFactor>(ctx, loop_bound_m), {s});
    if (i > 0) {
      add(std::make_shared<SmoothnessFactor>(ctx, dt, SmoothnessFactor::Body::kChassis),
          {traj.states[i - 1].data(), s});
      add(std::make_shared<SmoothnessFactor>(ctx, dt, SmoothnessFactor::Body::kArm),
          {traj.states[i - 1].data(), s});
      // The approach's steps (into the loop's entry included): the loop is held by the loop
      // bound and its length budget, the approach by nothing but this.
      if (i <= n_approach_opo && (cfg.sigma_step_nonholonomic_mps > 0 || cfg.sigma_step_speed_mps > 0))
        add(std::make_shared<ChassisStepFactor>(ctx, dt), {traj.states[i - 1].data(), s});
      if (cfg.sigma_step_limit_radps > 0)
        add(std::make_shared<StepLimitFactor>(ctx, dt), {traj.states[i - 1].data(), s});
    }
  }
  // Start: the robot's current state (pose and joints held; velocity too when at rest).
  problem.SetParameterBlockConstant(traj.states[0].data() + kStatePose);
  problem.SetParameterBlockConstant(traj.states[0].data() + kStateJoints);
  if (cfg.start_at_rest) {
    traj.states[0].segment<3>(kStateVel).setZero();
    traj.states[0].segment<kNumJoints>(kStateJointVel).setZero();
    problem.SetParameterBlockConstant(traj.states[0].data() + kStateVel);
    problem.SetParameterBlockConstant(traj.states[0].data() + kStateJointVel);
  }
  // End: the observation phase's last pose (the entry's, once around).
  {
    StateVector target = init_opo.states.back();
    target.segment<3>(kStateVel).setZero();
    target.segment<kNumJoints>(kStateJointVel).setZero();
    auto f = std::make_shared<StatePriorFactor>(ctx, target, cfg.end_mode == EndMode::kPoseAndZeroVelocity,
                                                cfg.sigma_end);
    add(f, {traj.states[N - 1].data()});
  }

  // Per-factor cost 0.5 * |r|^2, evaluated directly on the factors (cheap, no Ceres evaluator).
  auto factor_costs = [&]() {
    std::map<std::string, double> out;
    std::vector<double> r;
    for (const auto& [f, states] : factors) {
      r.resize(f->num_residuals());
      const double* p[2] = {states[0], states.size() > 1 ? states[1] : nullptr};
      f->evaluate(p, r.data(), nullptr);
      double c = 0.0;
      for (double v : r) c += 0.5 * v * v;
      out[f->name()] += c;
    }
    return out;
  };
  plan.solver.ran = true;
  plan.solver.jacobians = numeric ? "numeric" : "analytic";
  plan.solver.initial_factor_cost = factor_costs();

  ceres::Solver::Options opts;
  opts.minimizer_type = ceres::TRUST_REGION;
  opts.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  // The sparse Cholesky the installed Ceres has: Eigen's first (on this block-banded system no
  // slower than SuiteSparse in bench_planner, and in Ceres' default builds of 2.1 and 2.2), then
  // SuiteSparse, else a dense solve.
  if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)) {
    opts.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    opts.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  } else if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)) {
    opts.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    opts.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  } else {
    opts.linear_solver_type = ceres::DENSE_QR;
  }
  opts.max_num_iterations = cfg.max_iterations;
  opts.function_tolerance = cfg.function_tolerance;
  opts.num_threads = 1;
  opts.logging_type = ceres::SILENT;
  opts.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  const auto t_solve = Clock::now();
  log::debug(log::cat("planner setup (initial loop search, problem build): ", std::chrono::duration<double>(t_solve - t_begin).count() * 1e3, " ms"));
  ceres::Solve(opts, &problem, &summary);
  if (log::level() == log::Level::kDebug) log::debug(summary.FullReport());
  plan.solver.time_s = std::chrono::duration<double>(Clock::now() - t_solve).count();
  plan.solver.iterations = static_cast<int>(summary.iterations.size()) - 1;
  plan.solver.initial_cost = summary.initial_cost;
  plan.solver.final_cost = summary.final_cost;
  plan.solver.termination = ceres::TerminationTypeToString(summary.termination_type);
  plan.solver.final_factor_cost = factor_costs();
  if (summary.termination_type == ceres::FAILURE) {
    return Status::internal("the optimiser failed: " + summary.message);
  }
  // Joint limits are hinges in the graph; make them hard on the result.
  auto clamped = [&](const Trajectory& t) {
    Trajectory out;
    out.dt_s = t.dt_s;
    out.states = t.states;
    out.view_target = box;
    for (auto& st : out.states)
      for (int k = 0; k < kNumJoints; ++k) {
        const auto& l = robot.arm.joint_limits[k];
        st[kStateJoints + k] = std::clamp(st[kStateJoints + k], l.lower_rad, l.upper_rad);
      }
    return out;
  };
  // Violations of what must not happen (robot in view, collisions), as the plan's evaluation
  // counts them; LM continues from a result that has any.
  auto violations = [&](const Trajectory& t) {
    const PlanMetrics m = evaluate_plan(*kin, t, time_parameterize(*kin, t), req.target, req.map.get(), 0.0);
    return std::make_pair(m.self_observation_rate, m.collision_count);
  };
  Trajectory result = clamped(traj);
  int collisions_left = -1;  // in the result's evaluation (< 0: not evaluated)
  if (cfg.repair_iterations > 0) {
    auto v = violations(result);
    for (int done = 0; (v.first > 0.0 || v.second > 0) && done < cfg.repair_iterations;) {
      opts.max_num_iterations = std::min(std::max(1, cfg.max_iterations), cfg.repair_iterations - done);
      done += opts.max_num_iterations;
      const Trajectory before = traj;
      ceres::Solver::Summary more;
      ceres::Solve(opts, &problem, &more);
      bool better = false;
      Trajectory next;
      std::pair<double, int> vn;
      if (more.termination_type != ceres::FAILURE) {
        next = clamped(traj);
        vn = violations(next);
        log::info(log::cat("the plan saw the robot in ", v.first, " of its samples and collided in ", v.second,
                           "; ", more.iterations.size() - 1, " more LM iterations: ", vn.first, ", ", vn.second));
        better = vn.first < v.first || (vn.first == v.first && vn.second < v.second);
      }
      if (!better) {  // keep the result before the round; the blocks stay put
        std::copy(before.states.begin(), before.states.end(), traj.states.begin());
        break;
      }
      result = std::move(next);
      v = vn;
      plan.solver.iterations += static_cast<int>(more.iterations.size()) - 1;
      plan.solver.final_cost = more.final_cost;
      plan.solver.termination = ceres::TerminationTypeToString(more.termination_type);
      plan.solver.final_factor_cost = factor_costs();
    }
    collisions_left = v.second;
  }
  for (const auto& st : result.states)
    if (!st.allFinite()) return Status::internal("the optimiser produced a non-finite state");
  plan.trajectory = result;
  if (collisions_left != 0) {
    // A start that collides leads out along the approach, which may brush the obstacle again on
    // its way out: such a plan is checked from its observation phase on.
    const int from = plan.start_collision.empty() ? 0 : std::min(plan.approach_states, result.size() - 1);
    Trajectory checked = result;
    checked.states.erase(checked.states.begin(), checked.states.begin() + from);
    const TimedTrajectory tt = time_parameterize(*kin, result);
    const PlanMetrics m = evaluate_plan(*kin, checked, time_parameterize(*kin, checked), req.target, req.map.get(), 0.0);
    if (m.first_collision_t_s >= 0) {
      const double t_collision = tt.t_s[static_cast<std::size_t>(from)] + m.first_collision_t_s;
      // Keep the states before the colliding sample, less a margin for the map's voxels.
      constexpr int kCutStatesShort = 2;
      int keep = 0;
      while (keep < result.size() && tt.t_s[static_cast<std::size_t>(keep)] < t_collision) ++keep;
      keep = std::max(1, keep - kCutStatesShort);
      const int first = static_cast<int>(std::upper_bound(tt.t_s.begin(), tt.t_s.end(), t_collision) - tt.t_s.begin()) - 1;
      KinematicState ks;
      kin->compute(tt.config_at(result, t_collision), false, &ks);
      std::ostringstream os;
      os << "the optimised plan collides with the map after state " << first << " of " << result.size() << " ("
         << configuration_collision(*kin, ks, box, req.map.get()) << "); it ends at state " << keep - 1;
      plan.cut_short = os.str();
      log::warn(plan.cut_short);
      plan.trajectory.states.resize(static_cast<std::size_t>(keep));
      plan.approach_states = std::min(plan.approach_states, keep);
    }
  }
  if (debug)
    log::debug("execution, approach + loop: initial " + phase_times(init_opo, n_approach_opo) + "; optimised " +
               phase_times(result, n_approach_opo));
  plan.observation_complete_rate = complete_state_rate(*kin, plan.trajectory, plan.approach_states, req.target);
  plan.complete = plan.cut_short.empty() && plan.observation_complete_rate >= cfg.complete_view_rate;
  if (!plan.complete) {
    if (!bent_loop)
      plan.feasibility = scan_view_feasibility(*kin, req.target, cfg, r_min, feasibility_radius, opo_circle->joints,
                                               req.map.get());
    plan.incomplete_reason = incomplete_reason(plan, cfg, box);
    log::info(plan.incomplete_reason);
  }
  plan.planning_time_s = std::chrono::duration<double>(Clock::now() - t_begin).count();
  return plan;
}

}  // namespace opo
