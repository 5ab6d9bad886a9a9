// Every factor's analytic Jacobian against central finite differences of its own residuals.
#include "opo/planning/factors.h"

#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "opo/core/geometry.h"
#include "planning_test_util.h"

namespace opo {
namespace {

constexpr double kFdStep = 1e-6;
// Residuals are whitened (O(1)..O(1e3)); relative error of a central difference ~1e-8 plus
// round-off of ~1e-10 / kFdStep.
constexpr double kRelTol = 1e-4;

// Returns the number of residual rows that were compared (rows with a non-zero residual, so
// hinges are tested where they are active).
int check_jacobian(const Factor& f, std::vector<StateVector> states, bool only_active_rows = true) {
  const int nr = f.num_residuals(), ns = f.num_states();
  std::vector<const double*> p(ns);
  for (int k = 0; k < ns; ++k) p[k] = states[k].data();
  std::vector<double> r(nr), rp(nr), rm(nr);
  std::vector<std::vector<double>> J(ns, std::vector<double>(nr * kStateDim));
  std::vector<double*> Jp(ns);
  for (int k = 0; k < ns; ++k) Jp[k] = J[k].data();
  f.evaluate(p.data(), r.data(), Jp.data());
  std::vector<double> r_only(nr);
  f.evaluate(p.data(), r_only.data(), nullptr);
  for (int i = 0; i < nr; ++i) EXPECT_NEAR(r[i], r_only[i], 1e-9 * std::max(1.0, std::abs(r[i])));
  int compared_rows = 0;
  for (int i = 0; i < nr; ++i) compared_rows += !only_active_rows || r[i] != 0.0;
  for (int k = 0; k < ns; ++k) {
    for (int j = 0; j < kStateDim; ++j) {
      const double keep = states[k][j];
      states[k][j] = keep + kFdStep;
      f.evaluate(p.data(), rp.data(), nullptr);
      states[k][j] = keep - kFdStep;
      f.evaluate(p.data(), rm.data(), nullptr);
      states[k][j] = keep;
      int part = 0;
      while (part < 3 && j >= kStatePartOffset[part + 1]) ++part;
      const bool declared = f.parts()[part];
      for (int i = 0; i < nr; ++i) {
        const double fd = (rp[i] - rm[i]) / (2 * kFdStep);
        if (!declared) {  // the solver never shows the factor undeclared parts
          EXPECT_EQ(fd, 0.0) << f.name() << " reads undeclared variable " << j;
          continue;
        }
        if (only_active_rows && r[i] == 0.0) continue;
        const double an = J[k][i * kStateDim + j];
        EXPECT_NEAR(an, fd, kRelTol * std::max(1.0, std::abs(fd)))
            << f.name() << ": residual " << i << ", state " << k << ", variable " << j;
      }
    }
  }
  return compared_rows;
}

StateVector state_near(const RobotConfig& c, std::mt19937& rng, double noise) {
  std::normal_distribution<double> n(0.0, 1.0);
  RobotConfig q = c, rate;
  for (int i = 0; i < kConfigDim; ++i) {
    q[i] += noise * n(rng);
    rate[i] = 0.3 * n(rng);
  }
  return make_state(q, rate);
}

// A configuration on a circle around the box, camera aimed at it.
RobotConfig looking_config(const GravityBox& box, double R, double phi) {
  const Eigen::Vector3d base(box.center.x() + R * std::cos(phi), box.center.y() + R * std::sin(phi),
                             phi + kPi / 2);
  JointVector seed;
  seed << kPi / 2, 0, 0, 0.3, 0, 0, 0;
  RobotConfig c;
  c << base, look_at_joints(*test::bundled_kinematics(), base, box.center, seed);
  return c;
}

TEST(Factors, CompletenessAspectFitJacobian) {
  const GravityBox box = test::make_box(2, 1, 1.0, 0.6, 0.8);
  auto ctx = test::make_context(box);
  CompletenessFactor f(ctx);
  std::mt19937 rng(1);
  int rows = 0;
  for (int t = 0; t < 40; ++t) {
    const StateVector s = state_near(looking_config(box, 2.0, 0.3 * t), rng, 0.05);
    rows += check_jacobian(f, {s});
  }
  EXPECT_GT(rows, 100);
}

TEST(Factors, ScaledFactorScalesResidualsAndJacobians) {
  const GravityBox box = test::make_box(2, 1, 1.0, 0.6, 0.8);
  auto ctx = test::make_context(box);
  auto inner = std::make_shared<CompletenessFactor>(ctx);
  constexpr double kWeight = 0.37;
  ScaledFactor f(inner, kWeight);
  EXPECT_STREQ(f.name(), inner->name());  // costs are reported under the inner factor's name
  EXPECT_EQ(f.parts(), inner->parts());
  std::mt19937 rng(5);
  for (int t = 0; t < 10; ++t) {
    const StateVector s = state_near(looking_config(box, 2.0, 0.6 * t), rng, 0.05);
    const double* p[1] = {s.data()};
    std::vector<double> r(f.num_residuals()), ri(f.num_residuals());
    f.evaluate(p, r.data(), nullptr);
    inner->evaluate(p, ri.data(), nullptr);
    for (std::size_t i = 0; i < r.size(); ++i) EXPECT_DOUBLE_EQ(r[i], kWeight * ri[i]);
    check_jacobian(f, {s});
  }
}

TEST(Factors, CompletenessHingeJacobian) {
  const GravityBox box = test::make_box(2, 1, 1.0, 0.6, 0.8);
  PlannerConfig cfg;
  cfg.completeness_mode = CompletenessMode::kHinge;
  auto ctx = test::make_context(box, cfg);
  CompletenessFactor f(ctx);
  EXPECT_EQ(f.num_residuals(), 9);
  std::mt19937 rng(2);
  int rows = 0;
  for (int t = 0; t < 40; ++t) {
    // Too close and too far, so that both the containment and the fill hinges are active.
    const StateVector s = state_near(looking_config(box, t % 2 ? 1.2 : 6.0, 0.3 * t), rng, 0.05);
    rows += check_jacobian(f, {s});
  }
  EXPECT_GT(rows, 20);
}

TEST(Factors, CompletenessFailureStatesAreBoundedAndTurnTheCamera) {
  const GravityBox box = test::make_box(2, 0, 1.0, 1.0, 1.0);
  auto ctx = test::make_context(box);
  CompletenessFactor f(ctx);
  // Camera looking away from the object: behind.
  RobotConfig away = looking_config(box, 3.0, 0.0);
  away[2] += kPi;  // turn the chassis around
  const int nr = f.num_residuals();
  std::vector<double> r(nr), J(nr * kStateDim);
  const StateVector s = make_state(away, RobotConfig::Zero());
  const double* p = s.data();
  double* Jp = J.data();
  f.evaluate(&p, r.data(), &Jp);
  double rnorm = 0, jnorm = 0;
  for (double v : r) rnorm += v * v;
  for (double v : J) jnorm += v * v;
  EXPECT_GT(std::sqrt(rnorm), 10.0);
  EXPECT_LT(std::sqrt(rnorm), 1e3);
  EXPECT_GT(std::sqrt(jnorm), 1.0);  // never a zero Jacobian with a large residual
  // A small gradient step reduces the cost (the gradient points back toward the object).
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, kStateDim, Eigen::RowMajor>> Jm(J.data(), nr, kStateDim);
  const Eigen::Map<Eigen::VectorXd> rv(r.data(), nr);
  const StateVector g = Jm.transpose() * rv;
  StateVector s2 = s - 1e-4 * g / g.norm();
  std::vector<double> r2(nr);
  const double* p2 = s2.data();
  f.evaluate(&p2, r2.data(), nullptr);
  EXPECT_LT(Eigen::Map<Eigen::VectorXd>(r2.data(), nr).squaredNorm(), rv.squaredNorm());
  // Failure-state Jacobians also match finite differences.
  std::mt19937 rng(3);
  check_jacobian(f, {state_near(away, rng, 0.02)});
  // Camera inside the ellipsoid.
  RobotConfig inside = looking_config(box, 3.0, kPi);
  inside[0] = box.center.x() - 0.2;
  inside[1] = box.center.y();
  check_jacobian(f, {make_state(inside, RobotConfig::Zero())});
}

TEST(Factors, SelfObservationJacobianAndFcl) {
  PlannerConfig cfg;
  cfg.self_observation_margin_m = 0.3;  // make many spheres active
  auto ctx = test::make_context(test::make_box(3, 0, 1, 1, 1), cfg);
  SelfObservationFactor f(ctx);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  int rows = 0;
  const auto& lim = ctx->kinematics->robot().arm.joint_limits;
  for (int t = 0; t < 60; ++t) {
    RobotConfig c;
    c[0] = u(rng);
    c[1] = u(rng);
    c[2] = kPi * u(rng);
    for (int k = 0; k < kNumJoints; ++k) c[3 + k] = 0.5 * (lim[k].lower_rad + lim[k].upper_rad) + 0.45 * (lim[k].upper_rad - lim[k].lower_rad) * u(rng);
    rows += check_jacobian(f, {make_state(c, RobotConfig::Zero())});
  }
  EXPECT_GT(rows, 50);
  // FCL's penetration depth equals the analytic one.
  const Eigen::Vector3d n = Eigen::Vector3d(0.2, -0.5, 0.8).normalized();
  const double pen = fcl_sphere_halfspace_penetration(Eigen::Vector3d(0.1, 0.2, 0.3), 0.5, n, -0.1);
  EXPECT_NEAR(pen, n.dot(Eigen::Vector3d(0.1, 0.2, 0.3)) - 0.1 + 0.5, 1e-9);
  EXPECT_LT(fcl_sphere_halfspace_penetration(Eigen::Vector3d(0, 0, -2), 0.5, Eigen::Vector3d::UnitZ(), 0.0), 0.0);
}

TEST(Factors, SmoothnessJacobianAndWhitening) {
  auto ctx = test::make_context(test::make_box(3, 0, 1, 1, 1));
  const double dt = 0.3;
  SmoothnessFactor f(ctx, dt, SmoothnessFactor::Body::kChassis);
  SmoothnessFactor fa(ctx, dt, SmoothnessFactor::Body::kArm);
  std::mt19937 rng(5);
  for (int t = 0; t < 10; ++t) {
    check_jacobian(f, {state_near(RobotConfig::Zero(), rng, 1.0), state_near(RobotConfig::Zero(), rng, 1.0)}, false);
    check_jacobian(fa, {state_near(RobotConfig::Zero(), rng, 1.0), state_near(RobotConfig::Zero(), rng, 1.0)}, false);
  }
  // Whitened cost equals eᵀ Q⁻¹ e with Q = [[dt³/3, dt²/2], [dt²/2, dt]] Qc for one dof.
  StateVector a = StateVector::Zero(), b = StateVector::Zero();
  a[0] = 0.1;
  a[kStateVel] = 0.4;
  b[0] = 0.3;
  b[kStateVel] = 0.2;
  const double* p[2] = {a.data(), b.data()};
  std::vector<double> r(f.num_residuals());
  f.evaluate(p, r.data(), nullptr);
  Eigen::Matrix2d Q;
  Q << dt * dt * dt / 3, dt * dt / 2, dt * dt / 2, dt;
  Q *= ctx->config.qc_chassis;
  const Eigen::Vector2d e(0.1 + dt * 0.4 - 0.3, 0.4 - 0.2);
  EXPECT_NEAR(r[0] * r[0] + r[1] * r[1], e.dot(Q.inverse() * e), 1e-9);
}

TEST(Factors, ChassisStepJacobianAndValues) {
  auto ctx = test::make_context(test::make_box(3, 0, 1, 1, 1));
  const PlannerConfig& cfg = ctx->config;
  ASSERT_GT(cfg.sigma_step_nonholonomic_mps, 0.0);
  ASSERT_GT(cfg.sigma_step_speed_mps, 0.0);
  const double dt = 0.2;
  ChassisStepFactor f(ctx, dt);
  std::mt19937 rng(8);
  for (int t = 0; t < 20; ++t)
    check_jacobian(f, {state_near(RobotConfig::Zero(), rng, 1.0), state_near(RobotConfig::Zero(), rng, 1.0)}, false);
  // Analytic values: a step of 0.1 m along the mean heading (0.3 and 0.5 rad -> 0.4 rad) has no
  // sideways part; the same step turned by 90 degrees is all sideways.
  constexpr double kTol = 1e-12;
  constexpr double kStep = 0.1, kMeanYaw = 0.4;
  StateVector a = StateVector::Zero(), b = StateVector::Zero();
  a[kStatePose + 2] = 0.3;
  b[kStatePose + 2] = 0.5;
  std::vector<double> r(3);
  const double* p[2] = {a.data(), b.data()};
  for (const double turn : {0.0, kPi / 2}) {
    b[kStatePose] = kStep * std::cos(kMeanYaw + turn);
    b[kStatePose + 1] = kStep * std::sin(kMeanYaw + turn);
    f.evaluate(p, r.data(), nullptr);
    EXPECT_NEAR(std::hypot(r[0], r[1]), kStep / (dt * cfg.sigma_step_speed_mps), kTol);
    EXPECT_NEAR(r[2], turn == 0.0 ? 0.0 : kStep / (dt * cfg.sigma_step_nonholonomic_mps), kTol);
  }
}

TEST(Factors, StepLimitJacobianAndValues) {
  auto ctx = test::make_context(test::make_box(3, 0, 1, 1, 1));
  const PlannerConfig& cfg = ctx->config;
  const RobotModel& robot = ctx->kinematics->robot();
  ASSERT_GT(cfg.sigma_step_limit_radps, 0.0);
  const double dt = 0.2;
  StepLimitFactor f(ctx, dt);
  std::mt19937 rng(9);
  int rows = 0;
  for (int t = 0; t < 20; ++t)
    rows += check_jacobian(f, {state_near(RobotConfig::Zero(), rng, 0.5), state_near(RobotConfig::Zero(), rng, 0.5)});
  EXPECT_GT(rows, 40);  // steps of 0.5 rad exceed the limits (0.1-0.15 rad per 0.2 s)
  // Analytic values: joint 2 stepping 0.1 rad past its limit (either way), the heading within its;
  // each limit is the speed's over dt, at most max_state_step_rad.
  constexpr double kTol = 1e-9, kExcess = 0.1;
  auto limit = [&](double speed) { return std::min(speed * dt, cfg.max_state_step_rad); };
  StateVector a = StateVector::Zero(), b = StateVector::Zero();
  std::vector<double> r(f.num_residuals());
  const double* p[2] = {a.data(), b.data()};
  for (const double sign : {1.0, -1.0}) {
    b[kStateJoints + 1] = sign * (limit(robot.arm.max_joint_speed_radps[1]) + kExcess);
    b[kStatePose + 2] = 0.9 * limit(robot.chassis.max_angular_speed_radps);
    f.evaluate(p, r.data(), nullptr);
    for (int k = 0; k < f.num_residuals(); ++k)
      EXPECT_NEAR(r[k], k == 2 ? kExcess / (dt * cfg.sigma_step_limit_radps) : 0.0, kTol) << "row " << k;
  }
}

TEST(Factors, LimitAndConstraintJacobians) {
  auto ctx = test::make_context(test::make_box(3, 0, 1, 1, 1));
  std::mt19937 rng(6);
  std::normal_distribution<double> n(0, 1);
  JointLimitFactor jl(ctx);
  SpeedLimitFactor sl(ctx);
  CameraSpeedLimitFactor cs(ctx);
  constexpr double kCameraTimeSigma = 0.5;  // the candidate (off by default)
  PlannerConfig time_cfg;
  time_cfg.sigma_camera_time = kCameraTimeSigma;
  auto time_ctx = std::make_shared<PlanningContext>(*ctx);
  time_ctx->config = time_cfg;
  CameraSpeedLimitFactor ct(time_ctx, CameraSpeedLimitFactor::Mode::kTime);
  NonholonomicFactor nh(ctx);
  CameraHorizontalFactor ch(ctx);
  int rows_jl = 0, rows_sl = 0;
  for (int t = 0; t < 30; ++t) {
    StateVector s;
    for (int i = 0; i < kStateDim; ++i) s[i] = 3.0 * n(rng);  // beyond limits, fast
    rows_jl += check_jacobian(jl, {s});
    rows_sl += check_jacobian(sl, {s});
    rows_sl += check_jacobian(cs, {s});
    check_jacobian(ct, {s}, false);
    check_jacobian(nh, {s}, false);
    check_jacobian(ch, {s}, false);
  }
  EXPECT_GT(rows_jl, 30);
  EXPECT_GT(rows_sl, 30);
  {
    // Motion time: a chassis turning on the spot at w turns the camera at w, a share w / limit
    // of the angular limit.
    constexpr double kTol = 1e-9;
    constexpr double kTurnRadps = 0.2;
    StateVector s = StateVector::Zero();
    s[kStateVel + 2] = kTurnRadps;
    double r[2];
    const double* p[1] = {s.data()};
    ct.evaluate(p, r, nullptr);
    const RobotModel& robot = ctx->kinematics->robot();
    EXPECT_NEAR(r[1], kTurnRadps / robot.camera.max_angular_speed_radps / kCameraTimeSigma, kTol);
    EXPECT_STREQ(ct.name(), "camera_time");
  }
  StatePriorFactor pr(ctx, StateVector::Ones(), true, 0.1);
  check_jacobian(pr, {StateVector::Zero()}, false);
  ChassisSpeedPriorFactor sp(ctx);
  check_jacobian(sp, {StateVector::Ones()}, false);
  // Loop bound (box at (3, 0), bound 1.5 m): active outside, zero with a zero Jacobian inside.
  LoopBoundFactor lb(ctx, {1.5});
  // ... and a bound varying with the azimuth (an ellipse-like loop, 72 samples).
  std::vector<double> shape(72);
  for (int k = 0; k < 72; ++k) shape[k] = 1.2 + 0.5 * std::abs(std::cos(2 * kPi * k / 72));
  LoopBoundFactor lb_shaped(ctx, shape);
  int rows_lb = 0;
  for (int t = 0; t < 30; ++t) {
    StateVector s = StateVector::Zero();
    s[kStatePose] = 3.0 + 3.0 * n(rng);
    s[kStatePose + 1] = 3.0 * n(rng);
    rows_lb += check_jacobian(lb, {s});
    rows_lb += check_jacobian(lb_shaped, {s});
  }
  EXPECT_GT(rows_lb, 20);
  {
    StateVector s = StateVector::Zero();
    s[kStatePose] = 3.0 + 1.65;  // azimuth 0: bound 1.7 m, inside
    double r = 1.0;
    const double* p[1] = {s.data()};
    lb_shaped.evaluate(p, &r, nullptr);
    EXPECT_EQ(r, 0.0);
    s[kStatePose] = 3.0;
    s[kStatePose + 1] = 1.65;  // azimuth 90 degrees: bound 1.2 m, 0.45 m outside
    lb_shaped.evaluate(p, &r, nullptr);
    EXPECT_NEAR(r, (0.45 - 0.5 * 0.01) / PlannerConfig().sigma_loop_bound_m, 1e-6);
  }
  StateVector inside = StateVector::Zero();
  inside[kStatePose] = 3.5;
  double r_in = 1.0;
  const double* p_in[1] = {inside.data()};
  lb.evaluate(p_in, &r_in, nullptr);
  EXPECT_EQ(r_in, 0.0);
  StateVector outside = StateVector::Zero();
  outside[kStatePose] = 3.0;
  outside[kStatePose + 1] = 2.0;  // 0.5 m beyond the bound
  const double* p_out[1] = {outside.data()};
  lb.evaluate(p_out, &r_in, nullptr);
  EXPECT_NEAR(r_in, (0.5 - 0.5 * 0.01) / PlannerConfig().sigma_loop_bound_m, 1e-9);  // 1 cm quadratic onset
}

TEST(Factors, ObstacleJacobian) {
  std::vector<Eigen::Vector3d> wall;
  for (double y = -2; y <= 2; y += 0.05)
    for (double z = 0; z <= 2; z += 0.05) wall.emplace_back(0.5, y, z);
  auto ctx = test::make_context(test::make_box(-0.6, 0, 0.6, 0.6, 1.0));
  ctx->obstacles = std::make_shared<DistanceField>(wall, Eigen::Vector3d(-3, -3, -0.5),
                                                   Eigen::Vector3d(3, 3, 2.5), 0.05);
  ObstacleFactor f(ctx);
  std::mt19937 rng(7);
  int rows = 0;
  for (int t = 0; t < 30; ++t) {
    RobotConfig c = RobotConfig::Zero();
    c[2] = 0.3 * t;
    c[3] = 0.2 * t;
    c[4] = 0.5;
    rows += check_jacobian(f, {state_near(c, rng, 0.1)});
  }
  EXPECT_GT(rows, 30);
}

// The floor: zero with the arm up; with the arm swung down (shoulder pitch past 90 degrees) the
// wrist spheres and the camera are below their clearances, the rows are the analytic depths and
// the Jacobian matches finite differences; the chassis spheres never enter.
TEST(Factors, FloorJacobianAndDepths) {
  auto ctx = test::make_context(test::make_box(3, 0, 1, 1, 1));
  FloorFactor f(ctx);
  const RobotModel& robot = ctx->kinematics->robot();
  int arm = 0;
  for (const auto& sp : robot.spheres) arm += sp.on_arm();
  ASSERT_EQ(f.num_residuals(), arm + 1);
  std::vector<double> r(f.num_residuals());
  {
    RobotConfig up = RobotConfig::Zero();  // arm straight up: camera at about 1.3 m
    StateVector s = make_state(up, RobotConfig::Zero());
    const double* p[1] = {s.data()};
    f.evaluate(p, r.data(), nullptr);
    for (double v : r) EXPECT_EQ(v, 0.0);
  }
  std::mt19937 rng(8);
  int rows = 0;
  for (int t = 0; t < 30; ++t) {
    RobotConfig c = RobotConfig::Zero();
    c[3 + 1] = 1.9;   // shoulder pitch: upper arm nearly horizontal
    c[3 + 3] = 1.6;   // elbow: forearm pointing down
    StateVector s = state_near(c, rng, 0.1);
    rows += check_jacobian(f, {s});
    // Analytic depths.
    const double* p[1] = {s.data()};
    f.evaluate(p, r.data(), nullptr);
    KinematicState ks = ctx->kinematics->compute(state_config(s.data()));
    const double is = 1.0 / ctx->config.sigma_floor_m;
    int k = 0;
    for (int i = 0; i < static_cast<int>(robot.spheres.size()); ++i) {
      if (!robot.spheres[i].on_arm()) continue;
      const double want = std::max(0.0, robot.spheres[i].radius_m + ctx->config.floor_safety_m -
                                            ks.sphere_centers_world[i].z());
      EXPECT_NEAR(r[k++], want * is, 1e-6 * is);
    }
    const double cam = std::max(0.0, ctx->config.min_camera_height_m - ks.T_world_camera.translation().z());
    EXPECT_NEAR(r[k], cam * is, 1e-9 * is);
  }
  EXPECT_GT(rows, 30);
}

// Factors share one state's kinematics (computed once per configuration); two robots at the
// same configuration, or a robot model freed and another built in its place, must never see
// each other's poses.
TEST(Factors, SharedKinematicsNeverMixRobots) {
  const GravityBox box = test::make_box(0.0, 0.0, 0.6, 0.6, 0.6);
  PlannerConfig cfg;
  cfg.object_safety_m = 5.0;  // every sphere "penetrates": residuals are its distance to the box
  auto ctx_a = test::make_context(box, cfg);
  RobotModel lowered = ctx_a->kinematics->robot();
  lowered.chassis.T_base_arm.translation().z() -= 0.4;
  const RobotConfig c = looking_config(box, 1.0, 0.3);
  const double* p[1];
  const StateVector s = make_state(c, RobotConfig::Zero());
  p[0] = s.data();
  auto residuals = [&](const std::shared_ptr<PlanningContext>& ctx) {
    const ObstacleFactor f(ctx);
    std::vector<double> r(f.num_residuals());
    f.evaluate(p, r.data(), nullptr);
    return r;
  };
  auto reference = [&](const Kinematics& kin) {  // the sphere penetrations, from scratch
    const KinematicState ks = kin.compute(c);
    std::vector<double> r;
    for (std::size_t i = 0; i < kin.robot().spheres.size(); ++i) {
      const double pen = kin.robot().spheres[i].radius_m + ctx_a->config.object_safety_m -
                         box.signed_distance(ks.sphere_centers_world[i]);
      r.push_back(std::max(0.0, pen) / ctx_a->config.sigma_obstacle_m);
    }
    return r;
  };
  constexpr double kTol = 1e-12;
  auto expect_equal = [&](const std::vector<double>& a, const std::vector<double>& b) {
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], kTol) << "sphere " << i;
  };
  const std::vector<double> r_a = residuals(ctx_a);
  expect_equal(r_a, reference(*ctx_a->kinematics));
  for (int round = 0; round < 3; ++round) {
    auto ctx_b = std::make_shared<PlanningContext>(*ctx_a);
    ctx_b->kinematics = std::make_shared<const Kinematics>(lowered);
    const std::vector<double> r_b = residuals(ctx_b);
    expect_equal(r_b, reference(*ctx_b->kinematics));
    EXPECT_NE(r_a, r_b);
    expect_equal(residuals(ctx_a), r_a);
  }  // each round frees robot b; the next may be built at its address
}

// The aiming IK's residuals (look_at_joints): analytic Jacobian against central differences,
// with and without a wished camera position, the target in front of and behind the camera.
TEST(Factors, LookAtResidualJacobian) {
  const auto kin = test::bundled_kinematics();
  std::mt19937 rng(12);
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector3d wish(std::numeric_limits<double>::quiet_NaN(), -0.35, 1.0);
  int behind = 0, in_front = 0;
  for (int t = 0; t < 40; ++t) {
    const Eigen::Vector3d base(n(rng), n(rng), n(rng));
    const Eigen::Vector3d target = base + Eigen::Vector3d(2.0 * n(rng), 2.0 * n(rng), 0.8 + 0.3 * n(rng));
    JointVector q;
    for (int k = 0; k < kNumJoints; ++k) q[k] = 1.2 * n(rng);
    for (const Eigen::Vector3d* cib : {static_cast<const Eigen::Vector3d*>(nullptr), &wish}) {
      Eigen::Matrix<double, 6, kNumJoints> J;
      const Eigen::Matrix<double, 6, 1> r = look_at_residual(*kin, base, target, q, cib, &J);
      EXPECT_LT((r - look_at_residual(*kin, base, target, q, cib, nullptr)).norm(), 1e-12);
      for (int k = 0; k < kNumJoints; ++k) {
        JointVector qp = q, qm = q;
        qp[k] += kFdStep;
        qm[k] -= kFdStep;
        const Eigen::Matrix<double, 6, 1> fd = (look_at_residual(*kin, base, target, qp, cib, nullptr) -
                                                look_at_residual(*kin, base, target, qm, cib, nullptr)) /
                                               (2 * kFdStep);
        for (int i = 0; i < 6; ++i)
          EXPECT_NEAR(J(i, k), fd[i], kRelTol * std::max(1.0, std::abs(fd[i]))) << "row " << i << ", joint " << k;
      }
    }
    RobotConfig c;
    c << base, q;
    const Eigen::Vector3d p = kin->camera_pose(c).inverse() * target;
    (p.z() < 0.05 ? behind : in_front) += 1;
  }
  EXPECT_GE(behind, 5);
  EXPECT_GE(in_front, 5);
}

}  // namespace
}  // namespace opo
