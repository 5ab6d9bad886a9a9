// Initial guess, orbiting baseline and the Ceres solve. The only planning file with Ceres'
// solver headers.
#include "opo/planning/planner.h"

#include <ceres/ceres.h>

#include <chrono>
#include <cmath>
#include <sstream>

#include "opo/core/geometry.h"
#include "opo/core/log.h"
#include "opo/planning/factors.h"
#include "opo/planning/timing.h"

namespace opo {

ObservationTarget ObservationTarget::from_box(const GravityBox& box) {
  return {box, box.circumscribed_ellipsoid()};
}

const char* plan_method_name(PlanMethod m) { return m == PlanMethod::kOpo ? "opo" : "orbit"; }

std::string SolverSummary::brief_report() const {
  if (!ran) return "not optimised";
  std::ostringstream os;
  os << "LM (" << jacobians << " Jacobians): " << iterations << " iterations, cost "
     << initial_cost << " -> " << final_cost << ", " << time_s * 1e3 << " ms, " << termination;
  return os.str();
}

double paper_circle_radius(const RobotModel& robot, const GravityBox& box) {
  const PinholeCamera& cam = robot.camera.intrinsics;
  const double theta_x = 2.0 * std::atan((cam.width - 2.0 * robot.camera.fov_margin_x_px) / (2.0 * cam.fx));
  return ((box.extent.x() + box.extent.y()) / 4.0) / std::sin(theta_x / 2.0);
}

JointVector look_at_joints(const Kinematics& kin, const Eigen::Vector3d& base,
                           const Eigen::Vector3d& target, const JointVector& seed) {
  const RobotModel& robot = kin.robot();
  JointVector q = seed;
  auto residual = [&](const JointVector& qq) {
    RobotConfig c;
    c << base, qq;
    const Eigen::Isometry3d T = kin.camera_pose(c);
    const Eigen::Vector3d p = T.inverse() * target;
    Eigen::Vector3d r;
    r << p.x() / std::max(p.z(), 0.05), p.y() / std::max(p.z(), 0.05),
        T.linear().col(0).z();  // x axis horizontal
    if (p.z() < 0.05) r.head<2>() *= 10.0;
    return r;
  };
  constexpr double kReg = 1e-3;  // stay near the seed posture
  for (int it = 0; it < 50; ++it) {
    const Eigen::Vector3d r = residual(q);
    Eigen::Matrix<double, 3, kNumJoints> J;
    for (int k = 0; k < kNumJoints; ++k) {
      JointVector qp = q, qm = q;
      qp[k] += 1e-6;
      qm[k] -= 1e-6;
      J.col(k) = (residual(qp) - residual(qm)) / 2e-6;
    }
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
  return q;
}

namespace {

using Clock = std::chrono::steady_clock;

// Adapter: one of our factors as a Ceres cost function (analytic, or central differences over
// the same residuals for the --jacobians numeric reference).
class CeresFactor : public ceres::CostFunction {
 public:
  CeresFactor(std::shared_ptr<const Factor> f, bool numeric) : f_(std::move(f)), numeric_(numeric) {
    set_num_residuals(f_->num_residuals());
    for (int i = 0; i < f_->num_states(); ++i) mutable_parameter_block_sizes()->push_back(kStateDim);
  }
  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    if (!numeric_ || !jacobians) {
      f_->evaluate(params, residuals, jacobians);
      return true;
    }
    f_->evaluate(params, residuals, nullptr);
    const int nr = num_residuals();
    std::vector<double> rp(nr), rm(nr);
    for (int b = 0; b < f_->num_states(); ++b) {
      if (!jacobians[b]) continue;
      std::vector<std::vector<double>> copies(f_->num_states());
      std::vector<const double*> ptrs(f_->num_states());
      for (int k = 0; k < f_->num_states(); ++k) {
        copies[k].assign(params[k], params[k] + kStateDim);
        ptrs[k] = copies[k].data();
      }
      for (int j = 0; j < kStateDim; ++j) {
        const double h = 1e-6 * std::max(1.0, std::abs(params[b][j]));
        copies[b][j] = params[b][j] + h;
        f_->evaluate(ptrs.data(), rp.data(), nullptr);
        copies[b][j] = params[b][j] - h;
        f_->evaluate(ptrs.data(), rm.data(), nullptr);
        copies[b][j] = params[b][j];
        for (int i = 0; i < nr; ++i) jacobians[b][i * kStateDim + j] = (rp[i] - rm[i]) / (2 * h);
      }
    }
    return true;
  }

 private:
  std::shared_ptr<const Factor> f_;
  bool numeric_;
};

struct Circle {
  double radius_m;
  JointVector joints;  // look-at posture (identical on every point of the circle by symmetry)
};

JointVector default_posture() {
  JointVector q;
  q << kPi / 2, 0, 0, 0.3, 0, 0, 0;  // authors: camera to the left, ~17 degrees down
  return q;
}

Eigen::Vector3d circle_pose(const GravityBox& box, double R, double phi) {
  return {box.center.x() + R * std::cos(phi), box.center.y() + R * std::sin(phi), phi + kPi / 2};
}

// Fraction of circle samples whose chassis spheres are clear of the map.
double circle_clear_fraction(const Kinematics& kin, const GravityBox& box, double R,
                             const JointVector& q, const DistanceField* map, double safety) {
  if (!map || map->empty()) return 1.0;
  int clear = 0;
  constexpr int kSamples = 72;
  for (int i = 0; i < kSamples; ++i) {
    RobotConfig c;
    c << circle_pose(box, R, 2 * kPi * i / kSamples), q;
    const KinematicState s = kin.compute(c);
    bool ok = true;
    for (std::size_t k = 0; k < s.sphere_centers_world.size() && ok; ++k) {
      ok = map->distance(s.sphere_centers_world[k]) > kin.robot().spheres[k].radius_m + safety;
    }
    clear += ok;
  }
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

Trajectory initial_trajectory(const Kinematics& kin, const PlanRequest& req, const Circle& circle,
                              int N, double* entry_phi_out) {
  const GravityBox& box = req.target.box;
  const double R = circle.radius_m;
  double phi0 = -kPi / 2;
  if (req.start_pose) {
    const Eigen::Vector2d d = req.start_pose->head<2>() - box.center.head<2>();
    phi0 = std::atan2(d.y(), d.x());
  }
  *entry_phi_out = phi0;
  Eigen::Vector3d entry = circle_pose(box, R, phi0);
  std::vector<RobotConfig> configs;
  // Approach: from the robot's pose to the circle's nearest point (only when it is off it).
  int n_approach = 0;
  if (req.start_pose) {
    Eigen::Vector3d s = *req.start_pose;
    // Unwrap the entry heading to the start heading.
    entry.z() = s.z() + wrap_angle(entry.z() - s.z());
    const double dist = (entry.head<2>() - s.head<2>()).norm();
    const double dyaw = std::abs(entry.z() - s.z());
    const JointVector q_start = req.start_joints.value_or(circle.joints);
    const double dq = (q_start - circle.joints).cwiseAbs().maxCoeff();
    if (dist > 0.02 || dyaw > 0.02 || dq > 0.02) {
      const double loop_len = 2 * kPi * R;
      n_approach = std::clamp(static_cast<int>(std::round(N * dist / (dist + loop_len))) + 3, 3, N / 3);
      for (int i = 0; i < n_approach; ++i) {
        const double a = double(i) / n_approach;
        const double sm = a * a * (3 - 2 * a);  // smoothstep
        RobotConfig c;
        c.head<3>() = s + sm * (entry - s);
        c.tail<kNumJoints>() = q_start + sm * (circle.joints - q_start);
        configs.push_back(c);
      }
    }
    phi0 = entry.z() - kPi / 2;  // continue the unwrapped heading
  }
  const int n_loop = N - n_approach;
  for (int i = 0; i < n_loop; ++i) {
    const double phi = phi0 + 2 * kPi * i / (n_loop - 1);
    RobotConfig c;
    c << box.center.x() + R * std::cos(phi), box.center.y() + R * std::sin(phi), phi + kPi / 2,
        circle.joints;
    configs.push_back(c);
  }
  Trajectory traj;
  traj.states.resize(configs.size());
  for (std::size_t i = 0; i < configs.size(); ++i) traj.states[i] = make_state(configs[i], RobotConfig::Zero());
  return traj;
}

// Δt so that every interval of the trajectory respects the speed limits, then velocities by
// central differences.
void set_timing(const Kinematics& kin, double dt, Trajectory* traj) {
  traj->dt_s = dt;
  const int n = traj->size();
  for (int i = 0; i < n; ++i) {
    const int a = std::max(0, i - 1), b = std::min(n - 1, i + 1);
    const RobotConfig rate =
        (b > a) ? RobotConfig((state_config(traj->states[b]) - state_config(traj->states[a])) / ((b - a) * dt))
                : RobotConfig::Zero();
    traj->states[i] = make_state(state_config(traj->states[i]), rate);
  }
  (void)kin;
}

double required_dt(const Kinematics& kin, const Trajectory& traj) {
  double dt = 0.05;
  for (int i = 1; i < traj.size(); ++i) {
    dt = std::max(dt, 1.05 * segment_time_s(kin, state_config(traj.states[i - 1]),
                                            state_config(traj.states[i]), 4));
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

Result<Plan> plan_observation(std::shared_ptr<const Kinematics> kin, const PlanRequest& req,
                              const PlannerConfig& cfg, PlanMethod method) {
  const auto t_begin = Clock::now();
  if (Status s = validate_request(*kin, req, cfg); !s) return s;
  const RobotModel& robot = kin->robot();
  const GravityBox& box = req.target.box;

  // Circle: radius, then the look-at posture, then free space; grow the radius while blocked.
  auto make_circle = [&](PlanMethod m, double R0) -> Result<Circle> {
    for (double scale = 1.0; scale <= 1.61; scale += 0.1) {
      Circle c{R0 * scale, {}};
      const Eigen::Vector3d base = circle_pose(box, c.radius_m, -kPi / 2);
      c.joints = look_at_joints(*kin, base, box.center, default_posture());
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
  auto opo_circle = make_circle(PlanMethod::kOpo, circle_radius(robot, req.target, cfg, PlanMethod::kOpo));
  if (!opo_circle) return opo_circle.status();
  auto orbit_circle = make_circle(PlanMethod::kOrbit, circle_radius(robot, req.target, cfg, PlanMethod::kOrbit));
  if (!orbit_circle) return orbit_circle.status();

  double phi_opo = 0, phi_orbit = 0;
  Trajectory init_opo = initial_trajectory(*kin, req, *opo_circle, cfg.num_states, &phi_opo);
  Trajectory init_orbit = initial_trajectory(*kin, req, *orbit_circle, cfg.num_states, &phi_orbit);
  // Same N and Δt for both methods; Δt keeps both initial circles within the speed limits.
  const double dt = std::max(required_dt(*kin, init_opo), required_dt(*kin, init_orbit));
  set_timing(*kin, dt, &init_opo);
  set_timing(*kin, dt, &init_orbit);

  Plan plan;
  plan.method = method;
  if (method == PlanMethod::kOrbit) {
    plan.trajectory = init_orbit;
    plan.circle_radius_m = orbit_circle->radius_m;
    plan.planning_time_s = std::chrono::duration<double>(Clock::now() - t_begin).count();
    return plan;
  }
  plan.circle_radius_m = opo_circle->radius_m;

  // ---- factor graph
  auto ctx = std::make_shared<PlanningContext>();
  ctx->kinematics = kin;
  ctx->target = req.target.ellipsoid;
  ctx->target_box = box;
  ctx->fov = fov_box(robot.camera.intrinsics, robot.camera.fov_margin_x_px, robot.camera.fov_margin_y_px);
  ctx->config = cfg;
  ctx->obstacles = req.map;

  Trajectory traj = init_opo;
  const int N = traj.size();
  const bool numeric = cfg.jacobians == JacobianMode::kNumeric;
  ceres::Problem::Options popts;
  popts.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(popts);
  std::map<std::string, std::vector<ceres::ResidualBlockId>> blocks;
  auto add = [&](std::shared_ptr<const Factor> f, std::vector<double*> params) {
    blocks[f->name()].push_back(problem.AddResidualBlock(new CeresFactor(f, numeric), nullptr, params));
  };
  for (int i = 0; i < N; ++i) {
    double* s = traj.states[i].data();
    problem.AddParameterBlock(s, kStateDim);
    add(std::make_shared<CompletenessFactor>(ctx), {s});
    add(std::make_shared<SelfObservationFactor>(ctx), {s});
    add(std::make_shared<JointLimitFactor>(ctx), {s});
    add(std::make_shared<SpeedLimitFactor>(ctx), {s});
    add(std::make_shared<NonholonomicFactor>(ctx), {s});
    add(std::make_shared<ObstacleFactor>(ctx), {s});
    if (cfg.camera_horizontal) add(std::make_shared<CameraHorizontalFactor>(ctx), {s});
    if (i > 0) add(std::make_shared<SmoothnessFactor>(ctx, dt), {traj.states[i - 1].data(), s});
  }
  // Start: the robot's current state (pose and joints held; velocity too when at rest).
  if (cfg.start_at_rest) {
    traj.states[0].segment<3>(kStateVel).setZero();
    traj.states[0].segment<kNumJoints>(kStateJointVel).setZero();
    problem.SetParameterBlockConstant(traj.states[0].data());
  } else {
    std::vector<int> fixed = {0, 1, 2};
    for (int k = 0; k < kNumJoints; ++k) fixed.push_back(kStateJoints + k);
    problem.SetManifold(traj.states[0].data(), new ceres::SubsetManifold(kStateDim, fixed));
  }
  // End: close the observation loop at the circle's entry pose.
  {
    StateVector target = init_opo.states.back();
    target.segment<3>(kStateVel).setZero();
    target.segment<kNumJoints>(kStateJointVel).setZero();
    auto f = std::make_shared<StatePriorFactor>(ctx, target, cfg.end_mode == EndMode::kPoseAndZeroVelocity,
                                                cfg.sigma_end);
    add(f, {traj.states[N - 1].data()});
  }

  auto factor_costs = [&]() {
    std::map<std::string, double> out;
    for (const auto& [name, ids] : blocks) {
      ceres::Problem::EvaluateOptions eo;
      eo.residual_blocks = ids;
      eo.apply_loss_function = true;
      double cost = 0.0;
      problem.Evaluate(eo, &cost, nullptr, nullptr, nullptr);
      out[name] = cost;
    }
    return out;
  };
  plan.solver.ran = true;
  plan.solver.jacobians = numeric ? "numeric" : "analytic";
  plan.solver.initial_factor_cost = factor_costs();

  ceres::Solver::Options opts;
  opts.minimizer_type = ceres::TRUST_REGION;
  opts.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  opts.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  opts.sparse_linear_algebra_library_type =
      ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ? ceres::SUITE_SPARSE
                                                                            : ceres::EIGEN_SPARSE;
  opts.max_num_iterations = cfg.max_iterations;
  opts.function_tolerance = cfg.function_tolerance;
  opts.num_threads = 1;
  opts.logging_type = ceres::SILENT;
  opts.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  const auto t_solve = Clock::now();
  ceres::Solve(opts, &problem, &summary);
  plan.solver.time_s = std::chrono::duration<double>(Clock::now() - t_solve).count();
  plan.solver.iterations = static_cast<int>(summary.iterations.size()) - 1;
  plan.solver.initial_cost = summary.initial_cost;
  plan.solver.final_cost = summary.final_cost;
  plan.solver.termination = ceres::TerminationTypeToString(summary.termination_type);
  plan.solver.final_factor_cost = factor_costs();
  if (summary.termination_type == ceres::FAILURE) {
    return Status::internal("the optimiser failed: " + summary.message);
  }
  plan.trajectory = traj;
  plan.planning_time_s = std::chrono::duration<double>(Clock::now() - t_begin).count();
  return plan;
}

}  // namespace opo
