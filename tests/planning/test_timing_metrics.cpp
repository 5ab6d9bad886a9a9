#include <gtest/gtest.h>

#include "opo/core/geometry.h"
#include "opo/planning/plan_metrics.h"
#include "opo/planning/timing.h"
#include "planning_test_util.h"

namespace opo {
namespace {

TEST(Timing, RespectsEverySpeedLimit) {
  auto kin = test::bundled_kinematics();
  Trajectory traj;
  traj.dt_s = 0.1;
  RobotConfig a = RobotConfig::Zero(), b = RobotConfig::Zero();
  b[0] = 2.0;  // 2 m at 0.5 m/s: at least 4 s (the camera moves 2 m too)
  traj.states = {make_state(a, RobotConfig::Zero()), make_state(b, RobotConfig::Zero())};
  TimedTrajectory t = time_parameterize(*kin, traj);
  EXPECT_NEAR(t.execution_time_s, 4.0, 1e-6);
  b = a;
  b[3 + 0] = 1.0;  // joint 1 by 1 rad: 0.5 s at 2 rad/s, but the camera turns 1 rad at 0.5 rad/s
  traj.states[1] = make_state(b, RobotConfig::Zero());
  t = time_parameterize(*kin, traj);
  EXPECT_NEAR(t.execution_time_s, 2.0, 1e-3);
  EXPECT_LT((t.config_at(traj, 1.0) - 0.5 * b).norm(), 1e-9);
  // The state index reached: fractional between states, clamped at the ends.
  EXPECT_DOUBLE_EQ(t.index_at(-1.0), 0.0);
  EXPECT_NEAR(t.index_at(0.5), 0.25, 1e-9);
  EXPECT_DOUBLE_EQ(t.index_at(9.0), 1.0);
}

TEST(Timing, TheTimeIsSplitByTheLimitThatSetIt) {
  constexpr double kSumTol = 1e-9;  // the same substep times, summed in another order
  auto kin = test::bundled_kinematics();
  Trajectory traj;
  traj.dt_s = 0.1;
  RobotConfig a = RobotConfig::Zero();
  RobotConfig turn = a, reach = a, spin = a;
  turn[3 + 0] = 1.0;   // joint 1 by 1 rad: the camera's turn at 0.5 rad/s sets all of it (2 s)
  reach = turn;
  reach[3 + 3] = 1.2;  // the elbow alone (its turn moves the camera less than 0.5 rad/s allows)
  spin = reach;
  spin[2] = 3.0;       // the chassis turns 3 rad in place at 1 rad/s, the camera swinging with it
  for (const RobotConfig& c : {a, turn, reach, spin}) traj.states.push_back(make_state(c, RobotConfig::Zero()));
  const TimedTrajectory t = time_parameterize(*kin, traj);
  double sum = 0.0;
  for (double s : t.time_by_limit_s) sum += s;
  EXPECT_NEAR(sum, t.execution_time_s, kSumTol);
  const auto& by = t.time_by_limit_s;
  EXPECT_NEAR(by[int(TimeLimit::kCameraAngular)] + by[int(TimeLimit::kCameraLinear)] + by[int(TimeLimit::kJoint)] +
                  by[int(TimeLimit::kChassisAngular)],
              t.execution_time_s, kSumTol);
  EXPECT_EQ(by[int(TimeLimit::kChassisLinear)], 0.0);  // the chassis never drives
  // The first interval is the camera's turn alone: 2 s of camera_angular.
  TimeByLimit first{};
  segment_time_s(*kin, a, turn, 10, &first);
  EXPECT_NEAR(first[int(TimeLimit::kCameraAngular)], 2.0, 1e-3);
  EXPECT_NEAR(first[int(TimeLimit::kCameraAngular)], segment_time_s(*kin, a, turn), kSumTol);
  EXPECT_STREQ(time_limit_name(TimeLimit::kCameraLinear), "camera_linear");
}

TEST(Timing, TheCameraMovesFasterFartherFromTheTarget) {
  // The chassis drives 0.1 m along x; a box 10 m long in x sits at distance d right above the
  // camera, so d holds along the motion. The camera's limit is L d / fx (L = 277 px/s, about
  // 0.5 m/s per metre), capped at 1 m/s; the chassis' own limit is 0.5 m/s.
  constexpr double kTimeTol = 1e-3;
  auto kin = test::bundled_kinematics();
  const CameraModel& cam = kin->robot().camera;
  ASSERT_GT(cam.max_target_image_speed_pxps, 0.0);
  RobotConfig a = RobotConfig::Zero(), b = a;
  b[0] = 0.1;
  const Eigen::Vector3d c = kin->camera_pose(a).translation();
  auto time_at = [&](double d) {
    GravityBox box;
    box.extent = {10.0, 1.0, 0.2};
    box.center = c + Eigen::Vector3d(0.05, 0.0, d + 0.1);
    return segment_time_s(*kin, a, b, 10, nullptr, &box);
  };
  for (double d : {0.4, 0.6, 0.8}) {
    EXPECT_NEAR(time_at(d), 0.1 / (cam.max_target_image_speed_pxps * d / cam.intrinsics.fx), kTimeTol) << d;
    EXPECT_NEAR(cam.linear_speed_limit_mps(d), cam.max_target_image_speed_pxps * d / cam.intrinsics.fx, 1e-12);
  }
  EXPECT_NEAR(time_at(3.0), 0.1 / kin->robot().chassis.max_linear_speed_mps, kTimeTol);  // the chassis binds
  EXPECT_NEAR(segment_time_s(*kin, a, b), 0.1 / kin->robot().chassis.max_linear_speed_mps, kTimeTol);  // no target
  EXPECT_EQ(cam.linear_speed_limit_mps(100.0), cam.max_linear_speed_mps);  // the cap
  EXPECT_EQ(cam.linear_speed_limit_mps(0.0), cam.linear_speed_limit_mps(CameraModel::kMinTargetDistanceM));
}

TEST(PlanMetrics, SidewaysStepsOfTheChassis) {
  // Heading 0: 1 m forward, then 0.3 m to the left (sideways), then 0.2 m further along +y while
  // the heading turns to pi (mean heading pi/2: forward in the robot's frame): sideways 0.3 m of
  // a 1.5 m path.
  constexpr double kTol = 1e-12;
  auto kin = test::bundled_kinematics();
  Trajectory traj;
  traj.dt_s = 0.5;
  std::vector<RobotConfig> cs(4, RobotConfig::Zero());
  cs[1][0] = 1.0;
  cs[2][0] = 1.0;
  cs[2][1] = 0.3;
  cs[3] = cs[2];
  cs[3][1] = 0.5;
  cs[3][2] = kPi;  // the step 2 -> 3 at mean heading pi/2 is along the body x axis
  for (const auto& c : cs) traj.states.push_back(make_state(c, RobotConfig::Zero()));
  const ObservationTarget t = ObservationTarget::from_box(test::make_box(5, 5, 1, 1, 1));
  const PlanMetrics m = evaluate_plan(*kin, traj, time_parameterize(*kin, traj), t, nullptr, 0.0, 1);
  EXPECT_NEAR(m.chassis_path_length_m, 1.5, kTol);
  EXPECT_NEAR(m.chassis_sideways_m, 0.3, kTol);
}

TEST(PlanMetrics, SinglePoseChecks) {
  auto kin = test::bundled_kinematics();
  const auto& cam = kin->robot().camera.intrinsics;
  const ImageBox fov = fov_box(cam, 120, 90);
  const ObservationTarget t = ObservationTarget::from_box(test::make_box(0, 0, 1, 1, 1));
  // Camera 3.5 m away on -x, looking along +x at the box centre.
  Eigen::Matrix3d R;
  R.col(2) = Eigen::Vector3d::UnitX();
  R.col(0) = -Eigen::Vector3d::UnitY();
  R.col(1) = -Eigen::Vector3d::UnitZ();
  const Eigen::Isometry3d T = make_pose(Eigen::Vector3d(-3.0, 0, 0.5), R);
  EXPECT_TRUE(object_completely_in_view(cam, fov, T, t));
  // Too far: does not fill half of the FOV box.
  EXPECT_FALSE(object_completely_in_view(cam, fov, make_pose(Eigen::Vector3d(-12, 0, 0.5), R), t));
  // Too close: corners leave the image.
  EXPECT_FALSE(object_completely_in_view(cam, fov, make_pose(Eigen::Vector3d(-0.9, 0, 0.5), R), t));
  // Spheres: in front is in the frustum, behind or far to the side is not.
  EXPECT_TRUE(sphere_in_frustum(cam, T, Eigen::Vector3d(-2, 0, 0.5), 0.1));
  EXPECT_FALSE(sphere_in_frustum(cam, T, Eigen::Vector3d(-4, 0, 0.5), 0.1));
  EXPECT_FALSE(sphere_in_frustum(cam, T, Eigen::Vector3d(-2, 3, 0.5), 0.1));
  EXPECT_TRUE(sphere_in_frustum(cam, T, Eigen::Vector3d(-2, 0.62, 0.5), 0.1));  // grazing the edge
}

TEST(PlanMetrics, OrbitOfTheAuthorsSeesAStandardBox) {
  auto kin = test::bundled_kinematics();
  PlanRequest req;
  req.target = ObservationTarget::from_box(test::make_box(0, 0, 1.0, 1.0, 0.8));
  auto plan = plan_observation(kin, req, PlannerConfig(), PlanMethod::kOrbit);
  ASSERT_TRUE(plan.is_ok());
  const TimedTrajectory timing = time_parameterize(*kin, plan->trajectory);
  const PlanMetrics m = evaluate_plan(*kin, plan->trajectory, timing, req.target, nullptr, 0.0);
  EXPECT_EQ(m.samples, 239 * 10 + 1);
  EXPECT_NEAR(m.chassis_path_length_m, 2 * kPi * plan->circle_radius_m, 0.01);
  EXPECT_EQ(m.self_observation_rate, 0.0);
  EXPECT_LE(m.max_camera_speed_mps, kin->robot().camera.max_linear_speed_mps * 1.001);
  EXPECT_LE(m.max_camera_angular_speed_radps, kin->robot().camera.max_angular_speed_radps * 1.001);
  EXPECT_TRUE(m.joint_limits_ok);
}

}  // namespace
}  // namespace opo
