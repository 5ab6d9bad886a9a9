// Whole plans: the optimised method against the orbiting baseline, random problems, errors.
#include "opo/planning/planner.h"

#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <sstream>

#include "opo/core/geometry.h"
#include "opo/planning/plan_metrics.h"
#include "opo/planning/timing.h"
#include "planning_test_util.h"
#include "support/record.h"

namespace opo {
namespace {

constexpr double kMinCompleteness = 0.95;

struct Evaluated {
  Plan plan;
  PlanMetrics metrics;
};

Evaluated plan_and_evaluate(const PlanRequest& req, PlanMethod method,
                            const PlannerConfig& cfg = PlannerConfig()) {
  auto kin = test::bundled_kinematics();
  auto plan = plan_observation(kin, req, cfg, method);
  EXPECT_TRUE(plan.is_ok()) << plan.status().message();
  if (!plan) return {};
  const TimedTrajectory timing = time_parameterize(*kin, plan->trajectory);
  return {*plan, evaluate_plan(*kin, plan->trajectory, timing, req.target, req.map.get(),
                               plan->planning_time_s)};
}

// The 200 seeded random requests of RandomProblems: objects of 0.3-6 m at any yaw, half of
// them with a start pose 0.5-4.5 m off the object, 30 % with a 3 x 1.4 m wall segment near it.
std::vector<PlanRequest> random_problems(const Kinematics& kin) {
  std::mt19937 rng(2026);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<PlanRequest> out;
  constexpr int kProblems = 200;
  for (int p = 0; p < kProblems; ++p) {
    const double l = 0.3 + 5.7 * u(rng), w = 0.3 + (l - 0.3) * u(rng), h = 0.3 + 1.9 * u(rng);
    PlanRequest req;
    req.target = ObservationTarget::from_box(
        test::make_box(10 * u(rng) - 5, 10 * u(rng) - 5, l, w, h, 2 * kPi * u(rng)));
    if (u(rng) < 0.5) {
      const double a = 2 * kPi * u(rng), d = 0.5 * std::hypot(l, w) + 0.5 + 4 * u(rng);
      req.start_pose = Eigen::Vector3d(req.target.box.center.x() + d * std::cos(a),
                                       req.target.box.center.y() + d * std::sin(a),
                                       2 * kPi * u(rng) - kPi);
    }
    if (u(rng) < 0.3) {  // a wall segment near the object
      std::vector<Eigen::Vector3d> pts;
      const double a = 2 * kPi * u(rng), d = 0.5 * std::hypot(l, w) + 1.0 + 3 * u(rng);
      const Eigen::Vector2d c = req.target.box.center.head<2>() + d * Eigen::Vector2d(std::cos(a), std::sin(a));
      const Eigen::Vector2d t(-std::sin(a), std::cos(a));
      for (double s = -1.5; s <= 1.5; s += 0.05)
        for (double z = 0.1; z <= 1.5; z += 0.05) pts.emplace_back(c.x() + s * t.x(), c.y() + s * t.y(), z);
      const Eigen::Vector3d ctr = req.target.box.center;
      const double R = 2.5 * paper_circle_radius(kin.robot(), req.target.box) + 3.0;
      req.map = std::make_shared<DistanceField>(pts, Eigen::Vector3d(ctr.x() - R, ctr.y() - R, -0.2),
                                                Eigen::Vector3d(ctr.x() + R, ctr.y() + R, 2.5), 0.1);
    }
    out.push_back(std::move(req));
  }
  return out;
}

struct ObjectCase {
  const char* name;
  double l, w, h;
  double min_completeness;
};

class PlannerBeatsOrbit : public ::testing::TestWithParam<ObjectCase> {};

TEST_P(PlannerBeatsOrbit, CompleteNoSelfObservationShorterPath) {
  const ObjectCase c = GetParam();
  PlanRequest req;
  req.target = ObservationTarget::from_box(test::make_box(1.0, -2.0, c.l, c.w, c.h, 0.3));
  const Evaluated opo = plan_and_evaluate(req, PlanMethod::kOpo);
  const Evaluated orbit = plan_and_evaluate(req, PlanMethod::kOrbit);
  test::record("summary", "%-6s opo: completeness %.3f self-obs %.3f path %.2f m exec %.1f s | orbit: "
              "completeness %.3f self-obs %.3f path %.2f m exec %.1f s\n",
              c.name, opo.metrics.completeness_rate, opo.metrics.self_observation_rate,
              opo.metrics.chassis_path_length_m, opo.metrics.execution_time_s,
              orbit.metrics.completeness_rate, orbit.metrics.self_observation_rate,
              orbit.metrics.chassis_path_length_m, orbit.metrics.execution_time_s);
  EXPECT_GE(opo.metrics.completeness_rate, c.min_completeness);
  EXPECT_EQ(opo.metrics.self_observation_rate, 0.0);
  EXPECT_EQ(opo.metrics.collision_count, 0);
  EXPECT_GE(opo.metrics.min_camera_height_m, PlannerConfig().min_camera_height_m - 0.02);
  EXPECT_TRUE(opo.metrics.joint_limits_ok);
  EXPECT_LT(opo.metrics.chassis_path_length_m, orbit.metrics.chassis_path_length_m);
  EXPECT_GE(opo.metrics.completeness_rate, orbit.metrics.completeness_rate);
  EXPECT_EQ(opo.plan.trajectory.size(), 240);
  EXPECT_EQ(orbit.plan.trajectory.size(), 240);
  EXPECT_DOUBLE_EQ(opo.plan.trajectory.dt_s, orbit.plan.trajectory.dt_s);
}

INSTANTIATE_TEST_SUITE_P(Objects, PlannerBeatsOrbit,
                         ::testing::Values(ObjectCase{"bed", 2.04, 2.00, 1.26, kMinCompleteness},
                                           ObjectCase{"suv", 5.0, 2.6, 2.2, kMinCompleteness},
                                           ObjectCase{"chair", 0.5, 0.5, 0.5, kMinCompleteness}),
                         [](const auto& p) { return std::string(p.param.name); });

// Per sample of the box's sides and top (a 10 x 10 grid per face), the smallest incidence (angle
// between the face's normal and the ray to the camera, rad) at which a camera of the plan's
// observation phase has it in its image; pi when none does.
std::vector<double> best_incidence(const Kinematics& kin, const Plan& plan, const GravityBox& box) {
  constexpr int kGrid = 10;
  const PinholeCamera& cam = kin.robot().camera.intrinsics;
  std::vector<Eigen::Isometry3d> cameras;
  for (int i = plan.approach_states; i < plan.trajectory.size(); ++i)
    cameras.push_back(kin.camera_pose(state_config(plan.trajectory.states[i])));
  std::vector<double> out;
  for (int axis = 0; axis < 3; ++axis)
    for (int sign : {-1, 1}) {
      if (axis == 2 && sign < 0) continue;  // the bottom rests on the floor
      Eigen::Vector3d n_local = Eigen::Vector3d::Zero();
      n_local[axis] = sign;
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      for (int a = 0; a < kGrid; ++a)
        for (int b = 0; b < kGrid; ++b) {
          Eigen::Vector3d local = 0.5 * sign * box.extent[axis] * n_local.cwiseAbs();
          local[u] = ((a + 0.5) / kGrid - 0.5) * box.extent[u];
          local[v] = ((b + 0.5) / kGrid - 0.5) * box.extent[v];
          const Eigen::Vector3d p = box.center + box.rotation() * local, n = box.rotation() * n_local;
          double best = kPi;
          for (const Eigen::Isometry3d& T : cameras) {
            const Eigen::Vector3d ray = T.translation() - p;
            const auto uv = cam.project(T.inverse() * p, 0.05);
            if (uv && cam.in_image(*uv)) best = std::min(best, std::acos(std::clamp(n.dot(ray) / ray.norm(), -1.0, 1.0)));
          }
          out.push_back(best);
        }
    }
  return out;
}

TEST(Planner, TheObservationArcSeesWhatTheWholeLoopSeesOnAShorterPath) {
  // Bed, SUV and chair from a start off the loop: the observation phase is an arc of the loop,
  // as long as it takes to see every face sample at <= coverage_incidence_deg, or within
  // coverage_slack_deg of the best the loop gives it (the chair's sides, under a camera looking
  // down on them). Every sample the whole loop sees so, the arc sees too (the optimiser moves
  // the poses a little: a few degrees of tolerance), on a clearly shorter observation path.
  constexpr double kIncidenceTolDeg = 5.0;
  constexpr double kMaxArcPathRatio = 0.8;
  auto kin = test::bundled_kinematics();
  for (const GravityBox& box : {test::make_box(0, 0, 2.04, 2.0, 1.26, 0.3), test::make_box(6, 0, 5.0, 2.6, 2.2, -0.4),
                                test::make_box(1, -2, 0.5, 0.5, 0.5, 0.3)}) {
    PlanRequest req;
    req.target = ObservationTarget::from_box(box);
    req.start_pose = Eigen::Vector3d(box.center.x() - 1.0, box.center.y() - 5.0, 0.0);
    PlannerConfig loop_cfg;
    loop_cfg.observation_arc = false;
    const Evaluated arc = plan_and_evaluate(req, PlanMethod::kOpo);
    const Evaluated loop = plan_and_evaluate(req, PlanMethod::kOpo, loop_cfg);
    const std::vector<double> seen_arc = best_incidence(*kin, arc.plan, box);
    const std::vector<double> seen_loop = best_incidence(*kin, loop.plan, box);
    const double limit = PlannerConfig().coverage_incidence_deg * kPi / 180;
    const double slack = PlannerConfig().coverage_slack_deg * kPi / 180;
    int covered_by_loop = 0, missed_by_arc = 0;
    for (std::size_t k = 0; k < seen_loop.size(); ++k) {
      if (seen_loop[k] >= kPi / 2) continue;  // the loop never sees it from the front
      ++covered_by_loop;
      if (seen_arc[k] > std::max(limit, seen_loop[k] + slack) + kIncidenceTolDeg * kPi / 180) ++missed_by_arc;
    }
    const PlanPhaseMetrics pa = evaluate_plan_phases(*kin, arc.plan, req.target, nullptr);
    const PlanPhaseMetrics pl = evaluate_plan_phases(*kin, loop.plan, req.target, nullptr);
    test::record("summary", "box %.1f x %.1f: observation path arc %.2f m, loop %.2f m; %d samples seen by the loop, %d missed by the arc\n",
                 box.extent.x(), box.extent.y(), pa.observation.chassis_path_length_m, pl.observation.chassis_path_length_m,
                 covered_by_loop, missed_by_arc);
    EXPECT_GE(covered_by_loop, 400);  // the 400 samples of the sides at least (a top above the camera is not)
    EXPECT_EQ(missed_by_arc, 0);
    EXPECT_LT(pa.observation.chassis_path_length_m, kMaxArcPathRatio * pl.observation.chassis_path_length_m);
    EXPECT_GE(pa.observation.completeness_rate, kMinCompleteness);
    EXPECT_EQ(arc.metrics.collision_count, 0);
    EXPECT_EQ(arc.metrics.self_observation_rate, 0.0);
  }
}

TEST(Planner, ALowLongObjectsLoopHugsItsFaces) {
  // The bedroom's nightstand pair (1.63 x 0.47 x 0.67 m), start on the loop, no map: the loop is
  // shaped per direction to the nearest complete, robot-free view (never closer than the
  // footprint's clearance to the box's faces), so it is about as long as the orbit's circle
  // although it sees the whole object, where the orbit sees it rarely.
  constexpr double kClearanceTolM = 0.05;     // the optimiser's hinges are soft
  constexpr double kPathRatioToOrbit = 1.05;  // the loop's detours around the box's corners
  PlanRequest req;
  req.target = ObservationTarget::from_box(test::make_box(1.0, -2.0, 1.63, 0.47, 0.67, 0.3));
  const Evaluated opo = plan_and_evaluate(req, PlanMethod::kOpo);
  const Evaluated orbit = plan_and_evaluate(req, PlanMethod::kOrbit);
  test::record("summary", "path %.2f m, completeness %.3f | orbit %.2f m, %.3f\n", opo.metrics.chassis_path_length_m,
               opo.metrics.completeness_rate, orbit.metrics.chassis_path_length_m, orbit.metrics.completeness_rate);
  EXPECT_LT(opo.metrics.chassis_path_length_m, kPathRatioToOrbit * orbit.metrics.chassis_path_length_m);
  EXPECT_GE(opo.metrics.completeness_rate, kMinCompleteness);
  EXPECT_GT(opo.metrics.completeness_rate, orbit.metrics.completeness_rate);
  EXPECT_EQ(opo.metrics.self_observation_rate, 0.0);
  EXPECT_EQ(opo.metrics.collision_count, 0);
  const RobotModel& robot = test::bundled_kinematics()->robot();
  const PlannerConfig cfg;
  const GravityBox& box = req.target.box;
  for (const auto& st : opo.plan.trajectory.states) {
    const double d = box.signed_distance(Eigen::Vector3d(st[kStatePose], st[kStatePose + 1], box.center.z()));
    EXPECT_GE(d, robot.chassis.footprint_radius_m + cfg.object_safety_m - kClearanceTolM);
  }
}

TEST(Planner, StartOffTheCircleApproachesFirst) {
  PlanRequest req;
  req.target = ObservationTarget::from_box(test::make_box(0, 0, 1.0, 0.8, 0.9));
  req.start_pose = Eigen::Vector3d(-4.0, -3.0, 0.5);
  const Evaluated e = plan_and_evaluate(req, PlanMethod::kOpo);
  const StateVector& s0 = e.plan.trajectory.states.front();
  EXPECT_NEAR(s0[0], -4.0, 1e-9);  // the first state is the robot's current state
  EXPECT_NEAR(s0[1], -3.0, 1e-9);
  EXPECT_NEAR(s0[2], 0.5, 1e-9);
  EXPECT_EQ(e.metrics.collision_count, 0);
  EXPECT_LT(e.metrics.self_observation_rate, 0.05);  // turning on the spot at the start
  EXPECT_GT(e.metrics.completeness_rate, 0.6);       // the approach is not yet looking
  // The approach (Plan::approach_states) follows the path search to the loop's entry: with
  // nothing in the way, about the straight distance; its states are marked and evaluated on
  // their own, and the loop after it sees the object completely.
  ASSERT_GT(e.plan.approach_states, 0);
  EXPECT_FALSE(e.plan.approach_crosses_blocked);
  auto kin = test::bundled_kinematics();
  const PlanPhaseMetrics phases = evaluate_plan_phases(*kin, e.plan, req.target, nullptr);
  ASSERT_TRUE(phases.has_approach);
  const Eigen::Vector2d entry = e.plan.trajectory.states[e.plan.approach_states].head<2>();
  const double straight = (entry - req.start_pose->head<2>()).norm();
  constexpr double kApproachDetourRatio = 1.15;  // the GP smooths corners and turns; no obstacle
  test::record("summary", "approach from (-4, -3): %d states, path %.2f m (straight %.2f m), observation completeness %.3f\n",
               e.plan.approach_states, phases.approach.chassis_path_length_m, straight,
               phases.observation.completeness_rate);
  EXPECT_LT(phases.approach.chassis_path_length_m, kApproachDetourRatio * straight);
  // Below the loop's usual floor: the loop's first states still bring the arm from the
  // approach's panned posture into the loop's.
  constexpr double kMinObservationCompletenessAfterApproach = 0.9;
  EXPECT_GE(phases.observation.completeness_rate, kMinObservationCompletenessAfterApproach);
  EXPECT_EQ(phases.observation.collision_count + phases.approach.collision_count, e.metrics.collision_count);
}

TEST(Planner, FromAnArmLookingElsewhereTheArmTurnsWithoutFlailing) {
  // The living room's sofa round (a sim run at seed 1): the arm still holds the coffee table's
  // loop posture, the sofa cluster is 3 m away. Before the fix (start velocity free, full
  // completeness from the first approach state, 8 LM steps) the optimiser jumped state 1 by
  // 2.06 rad in one joint and the arm swept past the camera (self-observation 0.0017 of the
  // samples, 17 frames with robot pixels in the run); from rest alone the largest step was
  // 0.56 rad.
  constexpr double kMaxJointStepRad = 1.0;
  PlanRequest req;
  GravityBox sofa;
  sofa.center = {2.261805, 1.58206053, 0.486840367};
  sofa.yaw_rad = 0.0287741453;
  sofa.extent = {2.34524412, 2.26376494, 0.932335377};
  req.target = ObservationTarget::from_box(sofa);
  req.start_pose = Eigen::Vector3d(0.251241494, -0.902051049, 9.96942348);
  JointVector q;
  q << 2.55597806, -1.15699805, -0.275803455, 1.29390672, -0.181100368, 0.230761864, -0.47533388;
  req.start_joints = q;
  const Evaluated e = plan_and_evaluate(req, PlanMethod::kOpo);
  const auto& st = e.plan.trajectory.states;
  ASSERT_GT(st.size(), 2u);
  EXPECT_EQ(st.front().segment<kNumJoints>(kStateJointVel).norm(), 0.0);  // starts at rest
  double max_step = 0.0;
  for (std::size_t i = 1; i < st.size(); ++i)
    max_step = std::max(max_step, (st[i].segment<kNumJoints>(kStateJoints) - st[i - 1].segment<kNumJoints>(kStateJoints))
                                      .cwiseAbs()
                                      .maxCoeff());
  EXPECT_LT(max_step, kMaxJointStepRad);
  EXPECT_EQ(e.metrics.self_observation_rate, 0.0);
  EXPECT_EQ(e.metrics.collision_count, 0);
  const PlanPhaseMetrics phases = evaluate_plan_phases(*test::bundled_kinematics(), e.plan, req.target, nullptr);
  EXPECT_GE(phases.observation.completeness_rate, kMinCompleteness);
}

TEST(Planner, AReportThatDidNotConvergeNamesTheFactorHoldingTheCost) {
  // The SUV from an off-loop start (opo plan --object "6 0 1.1 0 5.0 2.6 2.2" --start "0 0 0"):
  // whether or not LM converges, the report says what it must.
  PlanRequest req;
  req.target = ObservationTarget::from_box(test::make_box(6.0, 0.0, 5.0, 2.6, 2.2));
  req.start_pose = Eigen::Vector3d::Zero();
  const Evaluated e = plan_and_evaluate(req, PlanMethod::kOpo);
  const SolverSummary& sv = e.plan.solver;
  ASSERT_FALSE(sv.final_factor_cost.empty());
  const auto [factor, share] = sv.dominant_final_factor();
  double largest = 0.0, total = 0.0;
  for (const auto& [name, cost] : sv.final_factor_cost) {
    largest = std::max(largest, cost);
    total += cost;
  }
  EXPECT_DOUBLE_EQ(sv.final_factor_cost.at(factor), largest);
  EXPECT_NEAR(share, largest / total, 1e-12);
  if (sv.termination != "CONVERGENCE") {
    EXPECT_NE(sv.brief_report().find("largest remaining cost: " + factor), std::string::npos) << sv.brief_report();
  } else {
    EXPECT_EQ(sv.brief_report().find("largest remaining cost"), std::string::npos);
  }
  test::record("summary", "SUV from the origin: %s\n", sv.brief_report().c_str());
}

TEST(Planner, RepairIterationsRemoveALastViewOfTheRobot) {
  // Problem 114 of RandomProblems (a 3.0 x 1.0 x 1.6 m object, no map, the robot off the loop):
  // after the 16 LM steps the plan still sees the robot (asserted below); the repair
  // rounds continue LM while the plan's own evaluation finds the robot in view or a collision,
  // and keep a round only when it is better.
  auto kin = test::bundled_kinematics();
  const PlanRequest req = random_problems(*kin)[114];
  PlannerConfig no_repair;
  no_repair.repair_iterations = 0;
  const Evaluated before = plan_and_evaluate(req, PlanMethod::kOpo, no_repair);
  const Evaluated after = plan_and_evaluate(req, PlanMethod::kOpo);
  test::record("summary", "repair: self-observation %.4f -> %.4f, completeness %.3f -> %.3f, LM iterations %d -> %d\n",
              before.metrics.self_observation_rate, after.metrics.self_observation_rate,
              before.metrics.completeness_rate, after.metrics.completeness_rate, before.plan.solver.iterations,
              after.plan.solver.iterations);
  ASSERT_GT(before.metrics.self_observation_rate, 0.0);  // the case still needs the repair
  EXPECT_EQ(before.plan.solver.iterations, no_repair.max_iterations);
  EXPECT_EQ(after.metrics.self_observation_rate, 0.0);
  EXPECT_EQ(after.metrics.collision_count, 0);
  EXPECT_GT(after.plan.solver.iterations, before.plan.solver.iterations);  // the kept round is reported
  EXPECT_LE(after.plan.solver.iterations, no_repair.max_iterations + PlannerConfig().repair_iterations);
  // Complete, or short of it for the reason the plan reports (the wall hides some directions).
  EXPECT_TRUE(after.plan.complete || after.plan.feasibility.infeasible()) << after.plan.incomplete_reason;
  // The repair only continues the same problem: the first 16 steps are those of the plain solve,
  // so a plan without violations comes out unchanged.
  PlanRequest clean;
  clean.target = ObservationTarget::from_box(test::make_box(0.5, 0.5, 1.5, 0.7, 1.0));
  const Evaluated c0 = plan_and_evaluate(clean, PlanMethod::kOpo, no_repair);
  const Evaluated c1 = plan_and_evaluate(clean, PlanMethod::kOpo);
  ASSERT_EQ(c0.metrics.self_observation_rate, 0.0);
  ASSERT_EQ(c0.metrics.collision_count, 0);
  ASSERT_EQ(c0.plan.trajectory.size(), c1.plan.trajectory.size());
  for (int i = 0; i < c0.plan.trajectory.size(); ++i) EXPECT_EQ(c0.plan.trajectory.states[i], c1.plan.trajectory.states[i]);
}

TEST(Planner, InfeasibleAndInvalidRequests) {
  auto kin = test::bundled_kinematics();
  PlanRequest req;
  req.target = ObservationTarget::from_box(test::make_box(0, 0, 1.0, 1.0, 1.0));
  req.start_pose = Eigen::Vector3d(0.2, 0.1, 0.0);  // inside the object
  auto r = plan_observation(kin, req, PlannerConfig(), PlanMethod::kOpo);
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInfeasible);
  EXPECT_NE(r.status().message().find("overlaps the object"), std::string::npos);

  req.start_pose = Eigen::Vector3d(std::nan(""), 0, 0);
  EXPECT_EQ(plan_observation(kin, req, PlannerConfig(), PlanMethod::kOpo).status().code(),
            StatusCode::kInvalidArgument);

  // A forest of pillars every 0.6 m around the object: no circle is free.
  std::vector<Eigen::Vector3d> walls;
  for (double x = -6; x <= 6; x += 0.6)
    for (double y = -6; y <= 6; y += 0.6)
      if (std::hypot(x, y) > 1.0)
        for (double z = 0.1; z < 2.0; z += 0.05) walls.emplace_back(x, y, z);
  req.start_pose.reset();
  req.map = std::make_shared<DistanceField>(walls, Eigen::Vector3d(-6, -6, -0.2),
                                            Eigen::Vector3d(6, 6, 2.5), 0.05);
  auto blocked = plan_observation(kin, req, PlannerConfig(), PlanMethod::kOpo);
  ASSERT_FALSE(blocked.is_ok());
  EXPECT_EQ(blocked.status().code(), StatusCode::kInfeasible);
  EXPECT_NE(blocked.status().message().find("no free space"), std::string::npos);
}

// A start inside a wall cannot give a collision-free plan: the plan says which sphere collides
// with what, and still leads out; a free start reports nothing.
TEST(Planner, AStartThatCollidesIsReported) {
  auto kin = test::bundled_kinematics();
  std::vector<Eigen::Vector3d> wall;
  for (double y = -1.5; y <= 1.5; y += 0.05)
    for (double z = 0.1; z <= 1.5; z += 0.05) wall.emplace_back(3.0, y, z);
  PlanRequest req;
  req.target = ObservationTarget::from_box(test::make_box(0, 0, 1.0, 1.0, 1.0));
  req.map = std::make_shared<DistanceField>(wall, Eigen::Vector3d(-6, -6, -0.2), Eigen::Vector3d(6, 6, 2.5), 0.05);
  req.start_pose = Eigen::Vector3d(3.0, 0.0, kPi);
  auto inside = plan_observation(kin, req, PlannerConfig(), PlanMethod::kOpo);
  ASSERT_TRUE(inside.is_ok()) << inside.status().message();
  EXPECT_NE(inside->start_collision.find("(chassis)"), std::string::npos) << inside->start_collision;
  EXPECT_NE(inside->start_collision.find("into the map"), std::string::npos) << inside->start_collision;
  req.start_pose = Eigen::Vector3d(-3.0, 0.0, 0.0);
  auto free_start = plan_observation(kin, req, PlannerConfig(), PlanMethod::kOpo);
  ASSERT_TRUE(free_start.is_ok()) << free_start.status().message();
  EXPECT_EQ(free_start->start_collision, "");
}

// An object 0.7 m from a wall: no pose between them frames it, so the observation phase is an
// arc over the free side, entered at the end nearer the start and driven to the other, forward
// (counter-clockwise) or backward (clockwise, heading kept on the counter-clockwise tangent);
// it never crosses the wall's side and nothing collides.
TEST(Planner, AnObjectAgainstAWallGetsAnArc) {
  auto kin = test::bundled_kinematics();
  constexpr double kWallX = 1.2;
  std::vector<Eigen::Vector3d> wall;
  for (double y = -4.0; y <= 4.0; y += 0.05)
    for (double z = 0.1; z <= 2.0; z += 0.05) wall.emplace_back(kWallX, y, z);
  PlanRequest req;
  req.target = ObservationTarget::from_box(test::make_box(0, 0, 1.0, 1.0, 1.0));
  req.map = std::make_shared<DistanceField>(wall, Eigen::Vector3d(-6, -6, -0.2), Eigen::Vector3d(6, 6, 2.5), 0.05);
  const double footprint = kin->robot().chassis.footprint_radius_m;
  // From below (azimuth -90 degrees, near the arc's clockwise end) the arc is driven backward;
  // from above, forward.
  for (const double y_start : {-2.5, 2.5}) {
    req.start_pose = Eigen::Vector3d(0.0, y_start, 0.0);
    auto plan = plan_observation(kin, req, PlannerConfig(), PlanMethod::kOpo);
    ASSERT_TRUE(plan.is_ok()) << plan.status().message();
    EXPECT_EQ(plan->cut_short, "");
    const PlanMetrics m =
        evaluate_plan(*kin, plan->trajectory, time_parameterize(*kin, plan->trajectory), req.target, req.map.get(), 0.0);
    EXPECT_EQ(m.collision_count, 0) << y_start;
    EXPECT_EQ(m.self_observation_rate, 0.0) << y_start;
    EXPECT_TRUE(plan->complete || plan->feasibility.infeasible()) << plan->incomplete_reason;
    int backward = 0, moving = 0;
    const auto& st = plan->trajectory.states;
    for (std::size_t i = static_cast<std::size_t>(plan->approach_states); i < st.size(); ++i) {
      EXPECT_LT(st[i][0], kWallX - footprint) << "state " << i << " from y " << y_start;
      if (i + 1 == st.size()) continue;
      const Eigen::Vector2d step(st[i + 1][0] - st[i][0], st[i + 1][1] - st[i][1]);
      if (step.norm() < 1e-3) continue;
      ++moving;
      backward += step.dot(Eigen::Vector2d(std::cos(st[i][2]), std::sin(st[i][2]))) < 0;
    }
    ASSERT_GT(moving, 0);
    // Nearly all of the arc's steps go one way (the ends may turn in place).
    constexpr double kMinOneWayShare = 0.9;
    if (y_start < 0) {
      EXPECT_GE(double(backward) / moving, kMinOneWayShare) << backward << " of " << moving;
    } else {
      EXPECT_LE(double(backward) / moving, 1 - kMinOneWayShare) << backward << " of " << moving;
    }
  }
}

// A loop entry behind the robot: the approach drives backward to it and turns a quarter turn
// onto the loop, rather than turning round, driving and turning a quarter turn more (about
// 270 degrees on the spot).
TEST(Planner, AnEntryBehindTheRobotIsReachedBackward) {
  auto kin = test::bundled_kinematics();
  PlanRequest req;
  req.target = ObservationTarget::from_box(test::make_box(0, 0, 1.0, 1.0, 1.0));
  req.start_pose = Eigen::Vector3d(0.0, -4.0, -kPi / 2);  // facing away from the object
  auto plan = plan_observation(kin, req, PlannerConfig(), PlanMethod::kOpo);
  ASSERT_TRUE(plan.is_ok()) << plan.status().message();
  ASSERT_GT(plan->approach_states, 2);
  const auto& st = plan->trajectory.states;
  double turned = 0.0;
  int backward = 0, moving = 0;
  for (int i = 1; i <= plan->approach_states; ++i) {
    turned += std::abs(st[i][2] - st[i - 1][2]);
    const Eigen::Vector2d step(st[i][0] - st[i - 1][0], st[i][1] - st[i - 1][1]);
    if (step.norm() < 0.01) continue;
    ++moving;
    backward += step.dot(Eigen::Vector2d(std::cos(st[i - 1][2]), std::sin(st[i - 1][2]))) < 0;
  }
  // A quarter turn, and what the optimiser adds while it aims the camera; 270 degrees forward.
  constexpr double kMaxApproachTurnRad = 0.75 * kPi;
  EXPECT_LT(turned, kMaxApproachTurnRad);
  ASSERT_GT(moving, 0);
  EXPECT_GT(backward, moving / 2) << backward << " of " << moving;
  // The orbit keeps the paper's approach: it turns round and drives forward.
  auto orbit = plan_observation(kin, req, PlannerConfig(), PlanMethod::kOrbit);
  ASSERT_TRUE(orbit.is_ok());
  double orbit_turned = 0.0;
  for (int i = 1; i <= orbit->approach_states; ++i)
    orbit_turned += std::abs(orbit->trajectory.states[i][2] - orbit->trajectory.states[i - 1][2]);
  EXPECT_GT(orbit_turned, kPi);
}

// Problem 43 of RandomProblems (a 5.2 x 2.6 m low object with the wall segment beside it): LM
// and its repair rounds leave an arm sphere in the wall. The plan ends before the collision,
// is incomplete and says where; what is left collides nowhere.
// Two nightstands side by side, a gap narrower than the chassis between them (the pair of the
// generated scene 18, its map as the simulator's run had it when it planned): the smaller one's
// loop is an arc whose end lies beside the other. Entered there, the approach's turn on the spot
// onto the loop sweeps the arm through the neighbour and the optimiser leaves it there, so the
// plan is cut short before its observation phase. The entry moved into the arc gives a free
// approach and a complete plan.
TEST(Planner, AnEntryBesideAnObstacleMovesAlongTheLoop) {
  auto kin = test::bundled_kinematics();
  std::vector<Eigen::Vector3d> occupied;
  {
    std::ifstream in(std::string(OPO_SOURCE_DIR) + "/tests/planning/data/nightstand_pair_map.xyz");
    ASSERT_TRUE(in.good());
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream ls(line);
      Eigen::Vector3d p;
      ASSERT_TRUE(static_cast<bool>(ls >> p.x() >> p.y() >> p.z())) << line;
      occupied.push_back(p);
    }
  }
  constexpr std::size_t kMapVoxels = 446;
  ASSERT_EQ(occupied.size(), kMapVoxels);
  GravityBox target;  // the cluster's box when it was planned for
  target.center = {-0.5224, 5.0944, 0.3126};
  target.extent = {0.6759, 0.4534, 0.6166};
  target.yaw_rad = 0.6916;
  PlanRequest req;
  req.target = ObservationTarget::from_box(target);
  // The simulator's grid: the room's corner (-7.10732, -9.32405) less the 0.5 m margin, to
  // within whole cells (the distances depend on where the voxels fall in the cells).
  req.map = std::make_shared<DistanceField>(occupied, Eigen::Vector3d(-3.45732, 2.02595, -0.2),
                                            Eigen::Vector3d(2.54268, 8.02595, 2.5), 0.05);
  req.start_pose = Eigen::Vector3d(1.8052, 1.9010, 8.5059);
  JointVector q;
  q << -0.1795, -1.1372, 0.0175, 1.9710, 0.0072, -0.4000, 0.0131;
  req.start_joints = q;
  PlannerConfig fixed_entry;
  fixed_entry.entry_shift_max_deg = 0.0;
  auto before = plan_observation(kin, req, fixed_entry, PlanMethod::kOpo);
  ASSERT_TRUE(before.is_ok()) << before.status().message();
  // The premise: at the arc's end the plan collides and is cut before it observes.
  ASSERT_NE(before->cut_short, "");
  EXPECT_FALSE(before->complete);
  auto plan = plan_observation(kin, req, PlannerConfig(), PlanMethod::kOpo);
  ASSERT_TRUE(plan.is_ok()) << plan.status().message();
  EXPECT_EQ(plan->cut_short, "");
  EXPECT_TRUE(plan->complete) << plan->incomplete_reason;
  const PlanMetrics m =
      evaluate_plan(*kin, plan->trajectory, time_parameterize(*kin, plan->trajectory), req.target, req.map.get(), 0.0);
  EXPECT_EQ(m.collision_count, 0);
  EXPECT_EQ(m.self_observation_rate, 0.0);
  EXPECT_GE(plan->observation_complete_rate, kMinCompleteness);
}

TEST(Planner, APlanThatStillCollidesIsCutShort) {
  auto kin = test::bundled_kinematics();
  const PlanRequest req = random_problems(*kin)[43];
  auto plan = plan_observation(kin, req, PlannerConfig(), PlanMethod::kOpo);
  ASSERT_TRUE(plan.is_ok()) << plan.status().message();
  ASSERT_NE(plan->cut_short, "");  // the case still needs the cut
  EXPECT_NE(plan->cut_short.find("collides with the map after state"), std::string::npos) << plan->cut_short;
  EXPECT_LT(plan->trajectory.size(), PlannerConfig().num_states);
  EXPECT_FALSE(plan->complete);
  EXPECT_NE(plan->incomplete_reason.find(plan->cut_short), std::string::npos) << plan->incomplete_reason;
  const PlanMetrics m =
      evaluate_plan(*kin, plan->trajectory, time_parameterize(*kin, plan->trajectory), req.target, req.map.get(), 0.0);
  EXPECT_EQ(m.collision_count, 0);
  EXPECT_LT(m.first_collision_t_s, 0.0);
}

TEST(Planner, NumericJacobiansGiveTheSamePlan) {
  PlanRequest req;
  req.target = ObservationTarget::from_box(test::make_box(0, 0, 1.2, 0.8, 0.8));
  // The closed loop over eight LM steps: central differences (~1e-8 relative) and analytic
  // Jacobians agree within 1e-3 of the cost. The observation arc's first step agrees as
  // closely; from its second on, the two non-converged paths part (a hinge the central
  // differences straddle), so it is compared over one.
  for (const bool arc : {false, true}) {
    PlannerConfig analytic;
    analytic.observation_arc = arc;
    analytic.max_iterations = arc ? 1 : 8;
    PlannerConfig numeric = analytic;
    numeric.jacobians = JacobianMode::kNumeric;
    const Evaluated a = plan_and_evaluate(req, PlanMethod::kOpo, analytic);
    const Evaluated n = plan_and_evaluate(req, PlanMethod::kOpo, numeric);
    EXPECT_NEAR(a.plan.solver.final_cost, n.plan.solver.final_cost, 1e-3 * a.plan.solver.final_cost + 1e-6) << arc;
    EXPECT_LT(a.plan.solver.final_cost, 0.5 * a.plan.solver.initial_cost);  // the step did something
    EXPECT_EQ(n.plan.solver.jacobians, "numeric");
  }
}

TEST(Planner, Deterministic) {
  PlanRequest req;
  req.target = ObservationTarget::from_box(test::make_box(0.5, 0.5, 1.5, 0.7, 1.0));
  const Evaluated a = plan_and_evaluate(req, PlanMethod::kOpo);
  const Evaluated b = plan_and_evaluate(req, PlanMethod::kOpo);
  ASSERT_EQ(a.plan.trajectory.size(), b.plan.trajectory.size());
  for (int i = 0; i < a.plan.trajectory.size(); ++i) {
    EXPECT_EQ(a.plan.trajectory.states[i], b.plan.trajectory.states[i]);
  }
}

// 200 seeded random problems: sizes 0.3-6 m, positions, start poses, obstacles nearby.
TEST(Planner, RandomProblems) {
  auto kin = test::bundled_kinematics();
  const std::vector<PlanRequest> problems = random_problems(*kin);
  int ok = 0, infeasible = 0, good = 0, low_camera = 0, reported_infeasible = 0, start_collisions = 0;
  const int kProblems = static_cast<int>(problems.size());
  // The floor factor is a hinge with sigma 1 mm: a plan may sink a little below its clearance,
  // where no posture frames the object and the completeness factor pulls the camera down (a tall
  // object with a wall near it). None may come near the floor (docs/results.md: the counts).
  constexpr double kFloorToleranceM = 0.02;
  constexpr double kLowestCameraM = 0.1;
  // The floor under the share of successful plans (observation phase complete or its
  // infeasibility reported, no self-observation, no collision, camera above the floor; the
  // measured share and the misses are in docs/results.md).
  constexpr double kMinSuccessRate = 0.95;
  double lowest_camera = 1e9;
  const double min_camera_height = PlannerConfig().min_camera_height_m - kFloorToleranceM;
  for (int p = 0; p < kProblems; ++p) {
    const PlanRequest& req = problems[p];
    const double l = req.target.box.extent.x(), w = req.target.box.extent.y(), h = req.target.box.extent.z();
    auto plan = plan_observation(kin, req, PlannerConfig(), PlanMethod::kOpo);
    if (!plan) {
      EXPECT_EQ(plan.status().code(), StatusCode::kInfeasible) << plan.status().message();
      ++infeasible;
      continue;
    }
    ++ok;
    for (const auto& s : plan->trajectory.states) ASSERT_TRUE(s.allFinite()) << "problem " << p;
    const TimedTrajectory timing = time_parameterize(*kin, plan->trajectory);
    const PlanMetrics m = evaluate_plan(*kin, plan->trajectory, timing, req.target, req.map.get(), 0.0);
    const PlanPhaseMetrics phases = evaluate_plan_phases(*kin, *plan, req.target, req.map.get());
    const PlanMetrics& obs = phases.observation;
    EXPECT_TRUE(m.joint_limits_ok) << "problem " << p;
    EXPECT_TRUE(std::isfinite(m.execution_time_s));
    lowest_camera = std::min(lowest_camera, m.min_camera_height_m);
    if (m.min_camera_height_m < min_camera_height) {
      ++low_camera;
      test::record("camera_low_" + std::to_string(p), "camera low %3d: %.3f m, box %.2f x %.2f x %.2f, start %s, map %s, completeness %.3f; object \"%.3f %.3f %.3f %.4f %.3f %.3f %.3f\" start \"%.3f %.3f %.3f\"\n", p,
                  m.min_camera_height_m, l, w, h, req.start_pose ? "given" : "on circle", req.map ? "wall" : "none",
                  m.completeness_rate, req.target.box.center.x(), req.target.box.center.y(), req.target.box.center.z(), req.target.box.yaw_rad, l, w, h,
                  req.start_pose ? req.start_pose->x() : 0.0, req.start_pose ? req.start_pose->y() : 0.0, req.start_pose ? req.start_pose->z() : 0.0);
    }
    // Complete, or incomplete with a reason that is an infeasibility the planner found (not the
    // optimiser falling short); either way free of the robot's own view and of collisions.
    EXPECT_EQ(plan->complete, plan->incomplete_reason.empty()) << "problem " << p;
    // A plan cut short before a collision it could not clear is a failure, however complete its
    // remaining states are.
    const bool complete = obs.completeness_rate >= kMinCompleteness && plan->cut_short.empty();
    const bool reported = !plan->complete && plan->feasibility.infeasible();
    // A start that already collides cannot give a collision-free plan: it must say so, and the
    // way out may collide only in the approach.
    const bool start_collides = !plan->start_collision.empty();
    start_collisions += start_collides;
    const int collisions = start_collides ? obs.collision_count : m.collision_count;
    const bool success = (complete || reported) && m.self_observation_rate == 0.0 && collisions == 0 &&
                         m.min_camera_height_m >= min_camera_height;
    good += success;
    reported_infeasible += success && (!complete || start_collides);
    if (!success) {
      test::record("unsuccessful_" + std::to_string(p), "unsuccessful %3d: box %.2f x %.2f x %.2f, start %s, map %s: completeness %.3f "
                  "self-obs %.3f collisions %d (approach %d); %s\n",
                  p, l, w, h, req.start_pose ? "given" : "on circle", req.map ? "wall" : "none",
                  obs.completeness_rate, m.self_observation_rate, m.collision_count, phases.approach.collision_count,
                  plan->complete ? "complete" : plan->incomplete_reason.c_str());
    }
  }
  test::record("summary", "random problems: %d planned, %d infeasible; success (collision-free, robot-free, and observation "
              "completeness >= %.2f or an infeasibility reported): %d / %d = %.1f%% (%d of them reported, %d starts "
              "colliding); camera below %.2f m: %d\n",
              ok, infeasible, kMinCompleteness, good, kProblems, 100.0 * good / kProblems, reported_infeasible,
              start_collisions, min_camera_height, low_camera);
  RecordProperty("success_rate", std::to_string(double(good) / kProblems));
  EXPECT_GT(ok, kProblems * 9 / 10);
  EXPECT_GE(double(good) / kProblems, kMinSuccessRate);
  // The camera sinks below the floor margin only where the arm swings during a long turn on
  // the spot, which the approach avoids by reversing (the count is in docs/results.md).
  constexpr int kMaxLowCameraPlans = 1;
  EXPECT_LE(low_camera, kMaxLowCameraPlans);
  EXPECT_GE(lowest_camera, kLowestCameraM);
}

}  // namespace
}  // namespace opo
