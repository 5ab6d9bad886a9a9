#include "opo/planning/factors.h"

#include <ceres/jet.h>

#include <cmath>

#include "opo/core/geometry.h"
#include "opo/core/plane.h"

namespace opo {
namespace {

using Jet6 = ceres::Jet<double, 6>;
using RowJ = Eigen::Matrix<double, Eigen::Dynamic, kStateDim, Eigen::RowMajor>;

// The value of a double or of a Jet (its scalar part), for branches taken on values only. Ceres'
// own helper for this is internal API.
inline double scalar_part(double x) { return x; }
template <int N>
double scalar_part(const ceres::Jet<double, N>& x) {
  return x.a;
}

// Copies a config-space Jacobian (rows x 10) into state columns (pose 0..2, joints 6..12).
void config_to_state_jacobian(const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, kConfigDim>>& Jc,
                              double* J_state) {
  Eigen::Map<RowJ> J(J_state, Jc.rows(), kStateDim);
  J.setZero();
  J.leftCols<3>() = Jc.leftCols<3>();
  J.middleCols<kNumJoints>(kStateJoints) = Jc.rightCols<kNumJoints>();
}

// Forward kinematics of a state's configuration, shared by the factors of that state. Ceres
// evaluates the residual blocks in the order they were added, a state's unary factors one after
// the other, so a one-entry cache per thread computes each configuration's kinematics once per
// evaluation instead of once per factor. The entry is keyed by the Kinematics object (weakly
// held, so a new object at a freed address never matches) and the configuration's exact values.
const KinematicState& state_kinematics(const PlanningContext& ctx, const RobotConfig& q, bool with_jacobians) {
  struct Entry {
    std::weak_ptr<const Kinematics> kin;
    RobotConfig q;
    bool has_jacobians = false;
    KinematicState state;
  };
  thread_local Entry e;
  const Kinematics& kin = *ctx.kinematics;
  if (e.kin.lock() != ctx.kinematics || e.q != q) {
    kin.compute(q, with_jacobians, &e.state);
    e.kin = ctx.kinematics;
    e.q = q;
    e.has_jacobians = with_jacobians;
  } else if (with_jacobians && !e.has_jacobians) {
    kin.add_jacobians(&e.state);
    e.has_jacobians = true;
  }
  return e.state;
}

// S * asinh(r / S): linear near 0, logarithmic beyond S, gradient never vanishes.
template <typename T>
T soft_saturate(const T& r, double S) {
  using std::log;
  using std::sqrt;
  const T x = r / S;
  const T ax = x < T(0.0) ? T(-x) : x;
  const T a = log(ax + sqrt(ax * ax + 1.0));
  return S * (x < T(0.0) ? T(-a) : a);
}

// Completeness residuals for a camera pose (R_wc, t_wc); T is double or a Jet.
// Rows: the paper's term (4 aspect-fit or 5 hinge rows), then 4 "in image" hinges that keep the
// union of the ellipsoid's box and the object box's projected corners inside the full image.
template <typename T>
void completeness_residuals(const Eigen::Matrix<T, 3, 3>& R_wc, const Eigen::Matrix<T, 3, 1>& t_wc,
                            const PlanningContext& ctx, T* r) {
  using std::atan2;
  using std::sqrt;
  const PlannerConfig& cfg = ctx.config;
  const PinholeCamera& cam = ctx.camera();
  const Ellipsoid& e = ctx.target;
  const int n_main = cfg.completeness_mode == CompletenessMode::kHinge ? 5 : 4;
  const int n = n_main + 4;
  const double S = cfg.completeness_saturation_px;
  const double inv_sigma = 1.0 / cfg.sigma_completeness_px;
  const double inv_sigma_img = 1.0 / cfg.sigma_in_image_px;

  const Eigen::Matrix3d M_world =
      e.rotation * e.radii.cwiseProduct(e.radii).asDiagonal() * e.rotation.transpose();
  const Eigen::Matrix<T, 3, 1> c = R_wc.transpose() * (e.center.cast<T>() - t_wc);
  const Eigen::Matrix<T, 3, 3> M = R_wc.transpose() * M_world.cast<T>() * R_wc;
  const Eigen::Matrix<T, 3, 3> K = cam.K().cast<T>();
  const Eigen::Matrix<T, 3, 3> C = K * (M - c * c.transpose()) * K.transpose();
  // The branch is decided on scalar parts only; inside test: cᵀ M⁻¹ c <= 1.
  const double c33 = scalar_part(C(2, 2));
  const double cz = scalar_part(c(2));
  Eigen::Vector3d c_scalar(scalar_part(c(0)), scalar_part(c(1)), cz);
  Eigen::Matrix3d Mc;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Mc(i, j) = scalar_part(M(i, j));
  const double m = c_scalar.dot(Mc.ldlt().solve(c_scalar));
  const T disc_x = C(0, 2) * C(0, 2) - C(0, 0) * C(2, 2);
  const T disc_y = C(1, 2) * C(1, 2) - C(1, 1) * C(2, 2);
  bool ok = m > 1.0 && cz > 0.0 && c33 < 0.0 && scalar_part(disc_x) > 0.0 &&
            scalar_part(disc_y) > 0.0;
  // Box corners in the camera; a corner at or behind the camera counts as a failure too.
  const auto corners = ctx.target_box.corners();
  Eigen::Matrix<T, 3, 1> pc[8];
  for (int k = 0; k < 8; ++k) {
    pc[k] = R_wc.transpose() * (corners[k].cast<T>() - t_wc);
    ok = ok && scalar_part(pc[k](2)) > 0.05;
  }
  if (!ok) {
    // Bounded fallback: bearing to the object centre, plus backing away along the optical axis
    // (h - c_z > 0 in every failure state, h = support of the ellipsoid along the axis).
    const T h = sqrt(M(2, 2));
    r[0] = cam.fx * atan2(c(0), c(2)) * inv_sigma;
    r[1] = cam.fy * atan2(c(1), c(2)) * inv_sigma;
    r[2] = (3.0 * S + cam.fx * (h - c(2))) * inv_sigma;
    for (int i = 3; i < n; ++i) r[i] = T(3.0 * S * inv_sigma);
    return;
  }
  const T sx = sqrt(disc_x), sy = sqrt(disc_y);
  const T x0 = (C(0, 2) + sx) / C(2, 2), x1 = (C(0, 2) - sx) / C(2, 2);
  const T y0 = (C(1, 2) + sy) / C(2, 2), y1 = (C(1, 2) - sy) / C(2, 2);
  const ImageBox& f = ctx.fov;
  auto hinge = [](const T& v) { return v > T(0.0) ? v : T(0.0); };
  if (cfg.completeness_mode == CompletenessMode::kAspectFit) {
    const T w = x1 - x0, hgt = y1 - y0;
    const double W = f.width(), H = f.height();
    const Eigen::Vector2d fc = f.center();
    T tw, th;
    if (scalar_part(w) * H >= scalar_part(hgt) * W) {
      tw = T(W);
      th = W * hgt / w;
    } else {
      th = T(H);
      tw = H * w / hgt;
    }
    r[0] = soft_saturate(T(x0 - (fc.x() - 0.5 * tw)), S) * inv_sigma;
    r[1] = soft_saturate(T(y0 - (fc.y() - 0.5 * th)), S) * inv_sigma;
    r[2] = soft_saturate(T(x1 - (fc.x() + 0.5 * tw)), S) * inv_sigma;
    r[3] = soft_saturate(T(y1 - (fc.y() + 0.5 * th)), S) * inv_sigma;
  } else {
    r[0] = soft_saturate(hinge(f.x_min - x0), S) * inv_sigma;
    r[1] = soft_saturate(hinge(f.y_min - y0), S) * inv_sigma;
    r[2] = soft_saturate(hinge(x1 - f.x_max), S) * inv_sigma;
    r[3] = soft_saturate(hinge(y1 - f.y_max), S) * inv_sigma;
    const T fill_x = (x1 - x0) / f.width(), fill_y = (y1 - y0) / f.height();
    const T fill = fill_x > fill_y ? fill_x : fill_y;
    r[4] = hinge(cfg.hinge_fill_ratio - fill) * f.width() * inv_sigma;
  }
  // Union of the ellipsoid box and the projected corners inside the full image (with a margin).
  T ux0 = x0, ux1 = x1, uy0 = y0, uy1 = y1;
  for (int k = 0; k < 8; ++k) {
    const T u = cam.fx * pc[k](0) / pc[k](2) + cam.cx;
    const T v = cam.fy * pc[k](1) / pc[k](2) + cam.cy;
    if (u < ux0) ux0 = u;
    if (u > ux1) ux1 = u;
    if (v < uy0) uy0 = v;
    if (v > uy1) uy1 = v;
  }
  const double mg = cfg.in_image_margin_px;
  r[n_main + 0] = soft_saturate(hinge(mg - ux0), S) * inv_sigma_img;
  r[n_main + 1] = soft_saturate(hinge(mg - uy0), S) * inv_sigma_img;
  r[n_main + 2] = soft_saturate(hinge(ux1 - (cam.width - mg)), S) * inv_sigma_img;
  r[n_main + 3] = soft_saturate(hinge(uy1 - (cam.height - mg)), S) * inv_sigma_img;
}

}  // namespace

// ---------------------------------------------------------------- completeness
void ScaledFactor::evaluate(const double* const* s, double* r, double** J) const {
  inner_->evaluate(s, r, J);
  const int n = inner_->num_residuals();
  for (int i = 0; i < n; ++i) r[i] *= weight_;
  if (!J) return;
  for (int k = 0; k < inner_->num_states(); ++k)
    if (J[k])
      for (int i = 0; i < n * kStateDim; ++i) J[k][i] *= weight_;
}

int CompletenessFactor::num_residuals() const {
  return (ctx_->config.completeness_mode == CompletenessMode::kHinge ? 5 : 4) + 4;
}

void CompletenessFactor::evaluate(const double* const* s, double* r, double** J) const {
  const RobotConfig q = state_config(s[0]);
  const int n = num_residuals();
  if (!J || !J[0]) {
    const Eigen::Isometry3d& T = state_kinematics(*ctx_, q, false).T_world_camera;
    completeness_residuals<double>(T.linear(), T.translation(), *ctx_, r);
    return;
  }
  const KinematicState& ks = state_kinematics(*ctx_, q, false);
  const FrameJacobian Jcam =
      ctx_->kinematics->frame_jacobian(ks, kNumJoints, ks.T_world_camera.translation());
  // Perturb the camera by a world-frame twist (dv, dw): t' = t + dv, R' = (I + [dw]x) R.
  Eigen::Matrix<Jet6, 3, 1> t;
  Eigen::Matrix<Jet6, 3, 3> R;
  const Eigen::Matrix3d R0 = ks.T_world_camera.linear();
  for (int i = 0; i < 3; ++i) t(i) = Jet6(ks.T_world_camera.translation()(i), i);
  Eigen::Matrix<Jet6, 3, 3> W;
  W << Jet6(0.0), -Jet6(0.0, 5), Jet6(0.0, 4), Jet6(0.0, 5), Jet6(0.0), -Jet6(0.0, 3),
      -Jet6(0.0, 4), Jet6(0.0, 3), Jet6(0.0);
  R = (Eigen::Matrix<Jet6, 3, 3>::Identity() + W) * R0.cast<Jet6>();
  Jet6 rj[9];
  completeness_residuals<Jet6>(R, t, *ctx_, rj);
  Eigen::Matrix<double, Eigen::Dynamic, 6> Jtw(n, 6);
  for (int i = 0; i < n; ++i) {
    r[i] = rj[i].a;
    Jtw.row(i) = rj[i].v.transpose();
  }
  config_to_state_jacobian(Jtw * Jcam, J[0]);
}

// ---------------------------------------------------------------- self-observation
int SelfObservationFactor::num_residuals() const {
  return static_cast<int>(ctx_->kinematics->robot().spheres.size());
}

void SelfObservationFactor::evaluate(const double* const* s, double* r, double** J) const {
  const RobotModel& robot = ctx_->kinematics->robot();
  const bool want_J = J && J[0];
  const KinematicState& ks = state_kinematics(*ctx_, state_config(s[0]), want_J);
  const Plane bottom_c = bottom_fov_plane(ctx_->camera(), ctx_->camera().height);
  const Plane bottom_w = transform_plane(ks.T_world_camera, bottom_c);
  const double ep = ctx_->config.self_observation_margin_m;
  const double inv_sigma = 1.0 / ctx_->config.sigma_self_observation_m;
  const int n = num_residuals();
  Eigen::Matrix<double, Eigen::Dynamic, kConfigDim> Jc;
  if (want_J) Jc.setZero(n, kConfigDim);
  const Eigen::Vector3d t = ks.T_world_camera.translation();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d& c = ks.sphere_centers_world[i];
    const double inflated = robot.spheres[i].radius_m + ep;
    const double E_cheap = bottom_w.signed_distance(c) + inflated;
    const bool fixed = i < static_cast<int>(ctx_->sphere_fixed_in_camera.size()) &&
                       ctx_->sphere_fixed_in_camera[i];
    if (E_cheap <= 0.0 || fixed) {
      r[i] = 0.0;
      continue;
    }
    // Active: the penetration depth of the inflated sphere into the in-view halfspace (FCL).
    double E = fcl_sphere_halfspace_penetration(c, inflated, bottom_w.normal, bottom_w.offset);
    if (!(E > 0.0)) E = E_cheap;  // contact reported no depth (tangency): keep the analytic value
    r[i] = E * inv_sigma;
    if (want_J) {
      const Eigen::Vector3d& nw = bottom_w.normal;
      const Eigen::Vector3d p = c - t;
      Jc.row(i) = (nw.transpose() * ks.J_spheres[i] - nw.transpose() * ks.J_camera.topRows<3>() -
                   p.cross(nw).transpose() * ks.J_camera.bottomRows<3>()) *
                  inv_sigma;
    }
  }
  if (want_J) config_to_state_jacobian(Jc, J[0]);
}

// ---------------------------------------------------------------- smoothness
SmoothnessFactor::SmoothnessFactor(std::shared_ptr<const PlanningContext> ctx, double dt_s,
                                   Body body)
    : Factor(std::move(ctx)), dt_(dt_s), body_(body) {
  if (!(dt_s > 0.0)) throw std::invalid_argument("SmoothnessFactor: dt must be positive");
}

void SmoothnessFactor::evaluate(const double* const* s, double* r, double** J) const {
  // Q⁻¹ = [[12/dt³, -6/dt²], [-6/dt², 4/dt]] ⊗ Qc⁻¹ = Uᵀ U with
  // U = [[sqrt(12/dt³), -sqrt(3/dt)], [0, sqrt(1/dt)]].
  const double u11 = std::sqrt(12.0 / (dt_ * dt_ * dt_)), u12 = -std::sqrt(3.0 / dt_),
               u22 = std::sqrt(1.0 / dt_);
  const double* a = s[0];
  const double* b = s[1];
  Eigen::Map<RowJ> Ja(J && J[0] ? J[0] : nullptr, J && J[0] ? num_residuals() : 0, kStateDim);
  Eigen::Map<RowJ> Jb(J && J[1] ? J[1] : nullptr, J && J[1] ? num_residuals() : 0, kStateDim);
  if (J && J[0]) Ja.setZero();
  if (J && J[1]) Jb.setZero();
  const bool chassis = body_ == Body::kChassis;
  const int dofs = chassis ? 3 : kNumJoints;
  const double w = 1.0 / std::sqrt(chassis ? ctx_->config.qc_chassis : ctx_->config.qc_arm);
  for (int d = 0; d < dofs; ++d) {
    const int p = (chassis ? kStatePose : kStateJoints) + d;
    const int v = (chassis ? kStateVel : kStateJointVel) + d;
    const double ep = a[p] + dt_ * a[v] - b[p];
    const double ev = a[v] - b[v];
    r[2 * d] = w * (u11 * ep + u12 * ev);
    r[2 * d + 1] = w * u22 * ev;
    if (J && J[0]) {
      Ja(2 * d, p) = w * u11;
      Ja(2 * d, v) = w * (u11 * dt_ + u12);
      Ja(2 * d + 1, v) = w * u22;
    }
    if (J && J[1]) {
      Jb(2 * d, p) = -w * u11;
      Jb(2 * d, v) = -w * u12;
      Jb(2 * d + 1, v) = -w * u22;
    }
  }
}

// ---------------------------------------------------------------- path efficiency
void ChassisSpeedPriorFactor::evaluate(const double* const* s, double* r, double** J) const {
  const double is = 1.0 / ctx_->config.sigma_chassis_speed_mps;
  r[0] = s[0][kStateVel] * is;
  r[1] = s[0][kStateVel + 1] * is;
  if (J && J[0]) {
    Eigen::Map<RowJ>(J[0], 2, kStateDim).setZero();
    J[0][kStateVel] = is;
    J[0][kStateDim + kStateVel + 1] = is;
  }
}

// ---------------------------------------------------------------- loop bound
void LoopBoundFactor::evaluate(const double* const* s, double* r, double** J) const {
  const double is = 1.0 / ctx_->config.sigma_loop_bound_m;
  const Eigen::Vector2d d(s[0][kStatePose] - ctx_->target_box.center.x(),
                          s[0][kStatePose + 1] - ctx_->target_box.center.y());
  const double n = d.norm();
  // Bound at the azimuth, and its derivative in the azimuth.
  const int m = static_cast<int>(bound_m_.size());
  double rb = bound_m_[0], drb = 0.0;
  if (m > 1) {
    double u = std::atan2(d.y(), d.x()) / (2 * kPi) * m;
    if (u < 0) u += m;
    const int i = std::min(static_cast<int>(u), m - 1);
    const double a = u - i, r0 = bound_m_[i], r1 = bound_m_[(i + 1) % m];
    rb = (1 - a) * r0 + a * r1;
    drb = (r1 - r0) * m / (2 * kPi);
  }
  const double e = n - rb;
  // A hinge with a quadratic onset over the first kOnset metres (no kink at the bound).
  constexpr double kOnset = 0.01;
  double g = 0.0, dg = 0.0;
  if (e >= kOnset) {
    g = e - 0.5 * kOnset;
    dg = 1.0;
  } else if (e > 0) {
    g = 0.5 * e * e / kOnset;
    dg = e / kOnset;
  }
  r[0] = g * is;
  if (J && J[0]) {
    Eigen::Map<RowJ>(J[0], 1, kStateDim).setZero();
    if (dg > 0 && n > 1e-12) {
      // d n / d p = d / n; d phi / d p = (-d_y, d_x) / n^2.
      J[0][kStatePose] = dg * (d.x() / n + drb * d.y() / (n * n)) * is;
      J[0][kStatePose + 1] = dg * (d.y() / n - drb * d.x() / (n * n)) * is;
    }
  }
}

// ---------------------------------------------------------------- start / end
StatePriorFactor::StatePriorFactor(std::shared_ptr<const PlanningContext> ctx, StateVector target,
                                   bool include_velocity, double sigma)
    : Factor(std::move(ctx)), target_(std::move(target)), include_velocity_(include_velocity),
      sigma_(sigma) {}

void StatePriorFactor::evaluate(const double* const* s, double* r, double** J) const {
  int row = 0;
  if (J && J[0]) Eigen::Map<RowJ>(J[0], num_residuals(), kStateDim).setZero();
  for (int k = 0; k < kStateDim; ++k) {
    const bool is_vel = (k >= kStateVel && k < kStateJoints) || k >= kStateJointVel;
    if (is_vel && !include_velocity_) continue;
    r[row] = (s[0][k] - target_[k]) / sigma_;
    if (J && J[0]) J[0][row * kStateDim + k] = 1.0 / sigma_;
    ++row;
  }
}

// ---------------------------------------------------------------- joint limits
void JointLimitFactor::evaluate(const double* const* s, double* r, double** J) const {
  const auto& lim = ctx_->kinematics->robot().arm.joint_limits;
  const double m = ctx_->config.joint_limit_margin_rad, is = 1.0 / ctx_->config.sigma_joint_limit_rad;
  if (J && J[0]) Eigen::Map<RowJ>(J[0], num_residuals(), kStateDim).setZero();
  for (int k = 0; k < kNumJoints; ++k) {  // one row per joint: only one side can be violated
    const double q = s[0][kStateJoints + k];
    const double over = q - (lim[k].upper_rad - m), under = (lim[k].lower_rad + m) - q;
    r[k] = over > 0 ? over * is : (under > 0 ? -under * is : 0.0);
    if (J && J[0] && (over > 0 || under > 0)) J[0][k * kStateDim + kStateJoints + k] = is;
  }
}

// ---------------------------------------------------------------- speed limits
void SpeedLimitFactor::evaluate(const double* const* s, double* r, double** J) const {
  const RobotModel& robot = ctx_->kinematics->robot();
  const double is = 1.0 / ctx_->config.sigma_speed;
  const bool want_J = J && J[0];
  Eigen::Map<RowJ> Jm(want_J ? J[0] : nullptr, want_J ? num_residuals() : 0, kStateDim);
  if (want_J) Jm.setZero();
  for (int k = 0; k < kNumJoints; ++k) {
    const double w = s[0][kStateJointVel + k];
    const double over = std::abs(w) - robot.arm.max_joint_speed_radps[k];
    r[k] = over > 0 ? over * is : 0.0;
    if (want_J && over > 0) Jm(k, kStateJointVel + k) = (w > 0 ? 1.0 : -1.0) * is;
  }
  const double vx = s[0][kStateVel], vy = s[0][kStateVel + 1], wz = s[0][kStateVel + 2];
  const double v = std::hypot(vx, vy);
  const double over_v = v - robot.chassis.max_linear_speed_mps;
  const double over_w = std::abs(wz) - robot.chassis.max_angular_speed_radps;
  r[kNumJoints] = over_v > 0 ? over_v * is : 0.0;
  r[kNumJoints + 1] = over_w > 0 ? over_w * is : 0.0;
  if (want_J && over_v > 0 && v > 0) {
    Jm(kNumJoints, kStateVel) = vx / v * is;
    Jm(kNumJoints, kStateVel + 1) = vy / v * is;
  }
  if (want_J && over_w > 0) Jm(kNumJoints + 1, kStateVel + 2) = (wz > 0 ? 1.0 : -1.0) * is;
}

void CameraSpeedLimitFactor::evaluate(const double* const* s, double* r, double** J) const {
  const RobotModel& robot = ctx_->kinematics->robot();
  const bool time = mode_ == Mode::kTime;
  const double is = 1.0 / (time ? ctx_->config.sigma_camera_time : ctx_->config.sigma_speed);
  const bool want_J = J && J[0];
  Eigen::Map<RowJ> Jm(want_J ? J[0] : nullptr, want_J ? num_residuals() : 0, kStateDim);
  if (want_J) Jm.setZero();
  // Camera twist V = J(q) q̇; |V_lin| and |V_ang| against the camera limits.
  const RobotConfig q = state_config(s[0]);
  const RobotConfig rate = state_config_rate(s[0]);
  const KinematicState& ks = state_kinematics(*ctx_, q, false);
  const Eigen::Vector3d pc = ks.T_world_camera.translation();
  const FrameJacobian Jc = ctx_->kinematics->frame_jacobian(ks, kNumJoints, pc);
  const Eigen::Matrix<double, 6, 1> V = Jc * rate;
  // The linear limit grows with the camera's distance to the target's box (image motion of the
  // target, CameraModel::linear_speed_limit_mps); where it is the binding limit, its gradient
  // (L / fx) * grad(d)^T * dc/dq enters the pose and joint columns.
  const CameraModel& cam = robot.camera;
  Eigen::Vector3d grad_d = Eigen::Vector3d::Zero();
  const double d = ctx_->target_box.signed_distance(pc, &grad_d);
  const double limits[2] = {cam.linear_speed_limit_mps(std::max(0.0, d)), cam.max_angular_speed_radps};
  const bool distance_scaled = cam.max_target_image_speed_pxps > 0.0 && d > CameraModel::kMinTargetDistanceM &&
                               limits[0] < cam.max_linear_speed_mps;
  Eigen::Matrix<double, 1, kConfigDim> d_limit = Eigen::Matrix<double, 1, kConfigDim>::Zero();
  if (distance_scaled) d_limit = (cam.max_target_image_speed_pxps / cam.intrinsics.fx) * grad_d.transpose() * Jc.topRows<3>();
  FrameJacobian D;
  bool have_D = false;
  for (int a = 0; a < 2; ++a) {
    const Eigen::Vector3d Va = V.segment<3>(3 * a);
    const double speed = Va.norm();
    const double over = speed - limits[a];
    if (time) {
      r[a] = speed / limits[a] * is;
      if (!want_J || !(speed > 1e-12)) continue;
    } else {
      r[a] = over > 0 ? over * is : 0.0;
      if (!want_J || !(over > 0) || !(speed > 0)) continue;
    }
    if (!have_D) {
      D = ctx_->kinematics->twist_config_derivative(ks, kNumJoints, pc, rate);
      have_D = true;
    }
    const Eigen::RowVector3d u = Va.transpose() / speed;
    const Eigen::Matrix<double, 1, kConfigDim> d_limit_a = a == 0 ? d_limit : Eigen::Matrix<double, 1, kConfigDim>::Zero();
    Eigen::Matrix<double, 1, kConfigDim> d_rate = u * Jc.middleRows<3>(3 * a);
    Eigen::Matrix<double, 1, kConfigDim> d_q = u * D.middleRows<3>(3 * a) - d_limit_a;
    if (time) {  // d(speed / limit) = d speed / limit - speed / limit^2 d limit
      d_rate /= limits[a];
      d_q = u * D.middleRows<3>(3 * a) / limits[a] - speed / (limits[a] * limits[a]) * d_limit_a;
    }
    const int row = a;
    for (int j = 0; j < 3; ++j) {
      Jm(row, kStatePose + j) = d_q[j] * is;
      Jm(row, kStateVel + j) = d_rate[j] * is;
    }
    for (int k = 0; k < kNumJoints; ++k) {
      Jm(row, kStateJoints + k) = d_q[3 + k] * is;
      Jm(row, kStateJointVel + k) = d_rate[3 + k] * is;
    }
  }
}

// ---------------------------------------------------------------- nonholonomic
void NonholonomicFactor::evaluate(const double* const* s, double* r, double** J) const {
  const double yaw = s[0][2], vx = s[0][kStateVel], vy = s[0][kStateVel + 1];
  const double is = 1.0 / ctx_->config.sigma_nonholonomic_mps;
  const double c = std::cos(yaw), sn = std::sin(yaw);
  r[0] = (-sn * vx + c * vy) * is;
  if (J && J[0]) {
    Eigen::Map<RowJ>(J[0], 1, kStateDim).setZero();
    J[0][2] = (-c * vx - sn * vy) * is;
    J[0][kStateVel] = -sn * is;
    J[0][kStateVel + 1] = c * is;
  }
}

// ---------------------------------------------------------------- chassis step
ChassisStepFactor::ChassisStepFactor(std::shared_ptr<const PlanningContext> ctx, double dt_s)
    : Factor(std::move(ctx)), dt_(dt_s) {
  if (!(dt_s > 0.0)) throw std::invalid_argument("ChassisStepFactor: dt must be positive");
}

void ChassisStepFactor::evaluate(const double* const* s, double* r, double** J) const {
  const PlannerConfig& cfg = ctx_->config;
  const double ip = cfg.sigma_step_speed_mps > 0.0 ? 1.0 / (dt_ * cfg.sigma_step_speed_mps) : 0.0;
  const double in = cfg.sigma_step_nonholonomic_mps > 0.0 ? 1.0 / (dt_ * cfg.sigma_step_nonholonomic_mps) : 0.0;
  const double dx = s[1][kStatePose] - s[0][kStatePose], dy = s[1][kStatePose + 1] - s[0][kStatePose + 1];
  const double ym = 0.5 * (s[0][kStatePose + 2] + s[1][kStatePose + 2]);
  const double c = std::cos(ym), sn = std::sin(ym);
  r[0] = dx * ip;
  r[1] = dy * ip;
  r[2] = (-sn * dx + c * dy) * in;
  const double dr2_dy = 0.5 * (-c * dx - sn * dy) * in;  // per state's heading
  for (int k = 0; k < 2; ++k) {
    if (!J || !J[k]) continue;
    Eigen::Map<RowJ> Jk(J[k], 3, kStateDim);
    Jk.setZero();
    const double sign = k == 0 ? -1.0 : 1.0;
    Jk(0, kStatePose) = sign * ip;
    Jk(1, kStatePose + 1) = sign * ip;
    Jk(2, kStatePose) = -sign * sn * in;
    Jk(2, kStatePose + 1) = sign * c * in;
    Jk(2, kStatePose + 2) = dr2_dy;
  }
}

// ---------------------------------------------------------------- step limits
StepLimitFactor::StepLimitFactor(std::shared_ptr<const PlanningContext> ctx, double dt_s)
    : Factor(std::move(ctx)), dt_(dt_s) {
  if (!(dt_s > 0.0)) throw std::invalid_argument("StepLimitFactor: dt must be positive");
}

void StepLimitFactor::evaluate(const double* const* s, double* r, double** J) const {
  const RobotModel& robot = ctx_->kinematics->robot();
  const double is = 1.0 / (dt_ * ctx_->config.sigma_step_limit_radps);
  // Row k: variable index in the state and its speed limit.
  auto row = [&](int k) {
    return k == 0 ? std::make_pair(kStatePose + 2, robot.chassis.max_angular_speed_radps)
                  : std::make_pair(kStateJoints + k - 1, robot.arm.max_joint_speed_radps[k - 1]);
  };
  for (int k = 0; k < 2; ++k)
    if (J && J[k]) Eigen::Map<RowJ>(J[k], num_residuals(), kStateDim).setZero();
  for (int k = 0; k < num_residuals(); ++k) {
    const auto [idx, limit] = row(k);
    const double d = s[1][idx] - s[0][idx];
    const double excess = std::abs(d) - std::min(limit * dt_, ctx_->config.max_state_step_rad);
    r[k] = excess > 0.0 ? excess * is : 0.0;
    if (excess <= 0.0) continue;
    const double g = (d > 0.0 ? 1.0 : -1.0) * is;
    if (J && J[0]) J[0][k * kStateDim + idx] = -g;
    if (J && J[1]) J[1][k * kStateDim + idx] = g;
  }
}

// ---------------------------------------------------------------- obstacles
int ObstacleFactor::num_residuals() const {
  return static_cast<int>(ctx_->kinematics->robot().spheres.size());
}

void ObstacleFactor::evaluate(const double* const* s, double* r, double** J) const {
  const RobotModel& robot = ctx_->kinematics->robot();
  const bool want_J = J && J[0];
  const KinematicState& ks = state_kinematics(*ctx_, state_config(s[0]), want_J);
  const int ns = static_cast<int>(robot.spheres.size());
  const double is = 1.0 / ctx_->config.sigma_obstacle_m;
  Eigen::Matrix<double, Eigen::Dynamic, kConfigDim> Jc;
  if (want_J) Jc.setZero(ns, kConfigDim);
  for (int i = 0; i < ns; ++i) {
    const Eigen::Vector3d& c = ks.sphere_centers_world[i];
    const double rad = robot.spheres[i].radius_m;
    // The larger of the two penetrations: occupancy map, target object box.
    double pen = 0.0;
    Eigen::Vector3d grad = Eigen::Vector3d::Zero();
    if (ctx_->obstacles && !ctx_->obstacles->empty()) {
      Eigen::Vector3d g;
      const double d = ctx_->obstacles->distance(c, &g);
      const double p = rad + ctx_->config.obstacle_safety_m - d;
      if (p > pen) {
        pen = p;
        grad = g;
      }
    }
    Eigen::Vector3d g;
    const double d = ctx_->target_box.signed_distance(c, &g);
    const double p = rad + ctx_->config.object_safety_m - d;
    if (p > pen) {
      pen = p;
      grad = g;
    }
    r[i] = pen * is;
    if (want_J && pen > 0) Jc.row(i) = -grad.transpose() * ks.J_spheres[i] * is;
  }
  if (want_J) config_to_state_jacobian(Jc, J[0]);
}

// ---------------------------------------------------------------- floor
FloorFactor::FloorFactor(std::shared_ptr<const PlanningContext> ctx) : Factor(std::move(ctx)) {
  const RobotModel& robot = ctx_->kinematics->robot();
  for (int i = 0; i < static_cast<int>(robot.spheres.size()); ++i)
    if (robot.spheres[i].on_arm()) arm_spheres_.push_back(i);
}

void FloorFactor::evaluate(const double* const* s, double* r, double** J) const {
  const RobotModel& robot = ctx_->kinematics->robot();
  const bool want_J = J && J[0];
  const KinematicState& ks = state_kinematics(*ctx_, state_config(s[0]), want_J);
  const double is = 1.0 / ctx_->config.sigma_floor_m;
  const int n = num_residuals();
  Eigen::Matrix<double, Eigen::Dynamic, kConfigDim> Jc;
  if (want_J) Jc.setZero(n, kConfigDim);
  // The floor's forbidden side {x : -z > 0}.
  const Eigen::Vector3d below(0, 0, -1);
  for (int k = 0; k + 1 < n; ++k) {
    const int i = arm_spheres_[k];
    const Eigen::Vector3d& c = ks.sphere_centers_world[i];
    const double inflated = robot.spheres[i].radius_m + ctx_->config.floor_safety_m;
    double pen = inflated - c.z();
    if (pen <= 0.0) {
      r[k] = 0.0;
      continue;
    }
    const double fcl_pen = fcl_sphere_halfspace_penetration(c, inflated, below, 0.0);
    if (fcl_pen > 0.0) pen = fcl_pen;  // tangency reports no depth: keep the analytic value
    r[k] = pen * is;
    if (want_J) Jc.row(k) = -ks.J_spheres[i].row(2) * is;
  }
  const double pen = ctx_->config.min_camera_height_m - ks.T_world_camera.translation().z();
  r[n - 1] = pen > 0.0 ? pen * is : 0.0;
  if (want_J && pen > 0.0) Jc.row(n - 1) = -ks.J_camera.row(2) * is;
  if (want_J) config_to_state_jacobian(Jc, J[0]);
}

// ---------------------------------------------------------------- camera horizontal
void CameraHorizontalFactor::evaluate(const double* const* s, double* r, double** J) const {
  const double is = 1.0 / ctx_->config.sigma_camera_horizontal;
  const bool want_J = J && J[0];
  const KinematicState& ks = state_kinematics(*ctx_, state_config(s[0]), false);
  const Eigen::Vector3d x = ks.T_world_camera.linear().col(0);
  r[0] = x.z() * is;
  if (want_J) {
    const FrameJacobian Jcam =
        ctx_->kinematics->frame_jacobian(ks, kNumJoints, ks.T_world_camera.translation());
    Eigen::Matrix<double, 1, 6> dz;
    dz << 0, 0, 0, x.y(), -x.x(), 0;
    config_to_state_jacobian(dz * Jcam * is, J[0]);
  }
}

}  // namespace opo
