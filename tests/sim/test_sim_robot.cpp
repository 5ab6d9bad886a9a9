// Collision physics of the simulated robot: a chassis that would enter a wall or an object, or an
// arm that would reach into one, stops there; the execution says what it met.
#include "opo/sim/sim_robot.h"

#include <gtest/gtest.h>

#include <random>

#include "opo/robot/kinematics.h"
#include "opo/sim/collider.h"

namespace opo {
namespace {

const std::string kScene = std::string(OPO_DATASETS_DIR) + "/scenes/bed_only.yaml";

// A straight chassis drive from the scene's start to (x, y), the arm held, in 40 states.
Trajectory drive(const Scene& sc, double x, double y) {
  Trajectory t;
  RobotConfig a;
  a << sc.start, sc.start_joints;
  RobotConfig b = a;
  b[0] = x;
  b[1] = y;
  for (int i = 0; i < 40; ++i) t.states.push_back(make_state(a + (b - a) * (i / 39.0), RobotConfig::Zero()));
  return t;
}

struct Driven {
  Execution exec;
  Eigen::Vector3d final_pose;
  int frames = 0;
};

Driven run(const Scene& sc, const Trajectory& t, bool physics, double back_off_m = 0.0) {
  SimRobotConfig cfg;
  cfg.physics = physics;
  cfg.contact_back_off_m = back_off_m;
  SimRobot robot(sc, cfg);
  Driven d;
  auto e = robot.execute(t, sc.start, 0.0, [&](RobotFrame&) {
    ++d.frames;
    return Result<FrameReply>(FrameReply::kContinue);
  });
  EXPECT_TRUE(e.is_ok()) << e.status().message();
  if (e) d.exec = *e;
  d.final_pose = robot.chassis_pose();
  return d;
}

TEST(SimPhysics, TheChassisStopsAtTheWall) {
  auto sc = load_scene(kScene);
  ASSERT_TRUE(sc.is_ok()) << sc.status().message();
  // The start is at (-2.2, -1.8); the wall at y = -2.5; the footprint's radius 0.3 m.
  const Trajectory t = drive(*sc, sc->start.x(), -3.2);
  const Driven free_run = run(*sc, t, false);
  const Driven stopped = run(*sc, t, true);
  EXPECT_TRUE(free_run.exec.contact.empty());
  EXPECT_EQ(stopped.exec.contact, "the chassis into the wall");
  const double r = sc->robot.chassis.footprint_radius_m;
  // Stopped at the last frame before the contact: within one frame's step (0.5 m/s at 10 Hz).
  constexpr double kFrameStepM = 0.05 + 1e-6;
  EXPECT_GE(stopped.final_pose.y(), -2.5 + r - 1e-3);
  EXPECT_LT(stopped.final_pose.y(), -2.5 + r + kFrameStepM);
  EXPECT_LT(stopped.frames, free_run.frames);
  EXPECT_LT(stopped.exec.execution_time_s, free_run.exec.execution_time_s);
  EXPECT_NEAR(free_run.final_pose.y(), -3.2, 1e-9);  // without physics it drives through
  // Where it touched: the footprint's edge on the wall, at most a frame's step into it, and the
  // wall's normal into the room (the plan's frame is the truth's here).
  ASSERT_TRUE(stopped.exec.contact_point && stopped.exec.contact_normal);
  constexpr double kNormalTol = 1e-6;
  EXPECT_LE(stopped.exec.contact_point->y(), -2.5 + 1e-6);
  EXPECT_GT(stopped.exec.contact_point->y(), -2.5 - kFrameStepM);
  EXPECT_NEAR(stopped.exec.contact_point->x(), sc->start.x(), 1e-6);
  EXPECT_NEAR((*stopped.exec.contact_normal - Eigen::Vector3d::UnitY()).norm(), 0.0, kNormalTol);
  EXPECT_FALSE(free_run.exec.contact_point);
  // With the bumper recovery it backs out along the way it came, by the back-off distance (to
  // within a frame's step), and the frames of the way back are rendered too.
  constexpr double kBackOffM = 0.3;
  const Driven backed = run(*sc, t, true, kBackOffM);
  EXPECT_EQ(backed.exec.contact, "the chassis into the wall");
  EXPECT_NEAR(backed.final_pose.y(), stopped.final_pose.y() + kBackOffM, kFrameStepM);
  EXPECT_NEAR(backed.final_pose.x(), stopped.final_pose.x(), 1e-6);
  EXPECT_GT(backed.frames, stopped.frames);
  EXPECT_GT(backed.exec.execution_time_s, stopped.exec.execution_time_s);
  EXPECT_NEAR(backed.exec.chassis_path_length_m, stopped.exec.chassis_path_length_m + kBackOffM, kFrameStepM);
  // From where it stopped, a plan away from the wall runs in full (a start touching may back out).
  SimRobotConfig cfg;
  cfg.contact_back_off_m = 0.0;
  SimRobot robot(*sc, cfg);
  ASSERT_TRUE(robot.execute(t, sc->start, 0.0, [](RobotFrame&) { return Result<FrameReply>(FrameReply::kContinue); }).is_ok());
  Trajectory back;
  RobotConfig a;
  a << robot.chassis_pose(), robot.joints();
  RobotConfig b = a;
  b[1] += 0.5;
  for (int i = 0; i < 10; ++i) back.states.push_back(make_state(a + (b - a) * (i / 9.0), RobotConfig::Zero()));
  auto e = robot.execute(back, robot.chassis_pose(), 0.0, [](RobotFrame&) { return Result<FrameReply>(FrameReply::kContinue); });
  ASSERT_TRUE(e.is_ok());
  EXPECT_TRUE(e->contact.empty());
}

// A stop request (FrameReply::kStop) takes effect at the frame it answers: what follows never
// happens, and the next execution goes on from there in time and place.
TEST(SimRobot, StopsWhereTheHandlerAsks) {
  auto sc = load_scene(kScene);
  ASSERT_TRUE(sc.is_ok()) << sc.status().message();
  const Trajectory t = drive(*sc, sc->start.x() + 1.0, sc->start.y());  // 1 m along x, free
  SimRobotConfig cfg;
  SimRobot robot(*sc, cfg);
  constexpr int kStopAt = 5;  // frames 0..5 happen
  int frames = 0;
  double last_index = -1.0, last_t = 0.0;
  auto e = robot.execute(t, sc->start, 0.0, [&](RobotFrame& f) {
    EXPECT_GE(f.trajectory_index, last_index);  // it moves forward along the states
    last_index = f.trajectory_index;
    last_t = f.rgbd.timestamp_s;
    return Result<FrameReply>(frames++ == kStopAt ? FrameReply::kStop : FrameReply::kContinue);
  });
  ASSERT_TRUE(e.is_ok()) << e.status().message();
  EXPECT_TRUE(e->stopped);
  EXPECT_TRUE(e->contact.empty());
  EXPECT_EQ(e->frames, kStopAt + 1);
  EXPECT_EQ(frames, kStopAt + 1);
  EXPECT_GT(last_index, 0.0);
  EXPECT_LT(last_index, t.size() - 1.0);
  // It stands at the stopping frame's configuration: the index's interpolated state.
  const int i = static_cast<int>(last_index);
  const double a = last_index - i;
  const RobotConfig expected = (1 - a) * state_config(t.states[i]) + a * state_config(t.states[i + 1]);
  constexpr double kPoseTolM = 1e-9;
  EXPECT_NEAR((robot.chassis_pose() - expected.head<3>()).norm(), 0.0, kPoseTolM);
  EXPECT_NEAR(e->chassis_path_length_m, expected.x() - sc->start.x(), kPoseTolM);
  ASSERT_EQ(robot.truth().size(), static_cast<std::size_t>(kStopAt + 1));
  // The next execution's first frame follows the last one by one frame period.
  Trajectory on;
  RobotConfig b;
  b << robot.chassis_pose(), robot.joints();
  RobotConfig c = b;
  c[0] += 0.2;
  for (int k = 0; k < 5; ++k) on.states.push_back(make_state(b + (c - b) * (k / 4.0), RobotConfig::Zero()));
  double first_t = -1.0;
  auto more = robot.execute(on, robot.chassis_pose(), 0.0, [&](RobotFrame& f) {
    if (first_t < 0) first_t = f.rgbd.timestamp_s;
    return Result<FrameReply>(FrameReply::kContinue);
  });
  ASSERT_TRUE(more.is_ok());
  EXPECT_FALSE(more->stopped);
  constexpr double kTimeTolS = 1e-9;
  EXPECT_NEAR(first_t - last_t, 1.0 / cfg.executor.frame_rate_hz, kTimeTolS);
}

// The nearest object surface by brute force over every triangle (the reference for the BVH
// query), leaving out the triangles on the floor as the collider does.
double brute_force_nearest(const Scene& sc, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const SceneObject& o : sc.objects)
    for (const Eigen::Vector3i& t : o.mesh_world.triangles) {
      const Eigen::Vector3d a = o.mesh_world.vertices[t[0]].cast<double>(), b = o.mesh_world.vertices[t[1]].cast<double>(),
                            c = o.mesh_world.vertices[t[2]].cast<double>();
      if (std::max({a.z(), b.z(), c.z()}) < MeshCollider::kFloorLevelM) continue;
      best = std::min(best, (closest_point_on_triangle(p, a, b, c) - p).norm());
    }
  return best;
}

TEST(SimPhysics, ClosestPointOnATriangleMatchesDenseSampling) {
  // Every Voronoi region of the triangle (vertices, edges, face) from 2000 random points; the
  // reference is the nearest of 5151 barycentric samples (spacing 1/100 of the edges).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  const Eigen::Vector3d a(0, 0, 0), b(1, 0.1, 0.2), c(0.3, 0.9, -0.1);
  constexpr int kSteps = 1000;
  constexpr double kTol = 2e-2;  // the sampling's spacing
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    const double d = (closest_point_on_triangle(p, a, b, c) - p).norm();
    double ref = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= kSteps; i += 10)
      for (int j = 0; i + j <= kSteps; j += 10) ref = std::min(ref, (a + (b - a) * i / kSteps + (c - a) * j / kSteps - p).norm());
    EXPECT_LE(d, ref + 1e-12);
    EXPECT_NEAR(d, ref, kTol) << k;
  }
}

TEST(SimPhysics, TheMeshColliderFindsTheNearestSurfaceAsBruteForceDoes) {
  auto sc = load_scene(kScene);
  ASSERT_TRUE(sc.is_ok());
  const MeshCollider collider(*sc);
  const GravityBox& bed = sc->objects.at(0).truth;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  constexpr double kMaxDistanceM = 0.4;
  constexpr double kTolM = 1e-5;  // the BVH works in single precision
  int found = 0;
  for (int k = 0; k < 300; ++k) {
    const Eigen::Vector3d p = bed.center + Eigen::Vector3d(u(rng) * (0.5 * bed.extent.x() + 0.5),
                                                           u(rng) * (0.5 * bed.extent.y() + 0.5), u(rng) * bed.extent.z());
    const double ref = brute_force_nearest(*sc, p);
    const auto hit = collider.nearest(p, kMaxDistanceM);
    ASSERT_EQ(hit.has_value(), ref < kMaxDistanceM) << k << ": reference " << ref;
    if (!hit) continue;
    ++found;
    EXPECT_NEAR(hit->distance_m, ref, kTolM);
    EXPECT_EQ(hit->object, 0);
  }
  EXPECT_GT(found, 100);  // most points are near the bed
}

TEST(SimPhysics, TheChassisStopsAtTheBedsMeshAndTheArmAtItsSurface) {
  auto sc = load_scene(kScene);
  ASSERT_TRUE(sc.is_ok());
  const GravityBox& bed = sc->objects.at(0).truth;
  const MeshCollider collider(*sc);
  const Kinematics kin(sc->robot);
  // Toward the bed's centre: the arm, held out over the chassis at the start posture, meets the
  // bed's mesh first; where it stopped, the robot is clear of it, and one frame's step on it
  // would not be.
  const Driven d = run(*sc, drive(*sc, bed.center.x(), bed.center.y()), true);
  EXPECT_EQ(d.exec.contact, "the arm into the bed");
  RobotConfig c;
  c << d.final_pose, sc->start_joints;
  EXPECT_LE(sim_contact(*sc, collider, kin, c).depth_m, 1e-3);
  const Eigen::Vector2d toward = (bed.center.head<2>() - d.final_pose.head<2>()).normalized();
  constexpr double kFrameStepM = 0.05 + 1e-6;
  c.head<2>() += kFrameStepM * toward;
  EXPECT_GT(sim_contact(*sc, collider, kin, c).depth_m, 0.0);
  // The contact model itself: an arm sphere in the bed's mattress is a contact of the arm.
  c << sc->start, sc->start_joints;
  EXPECT_LE(sim_contact(*sc, collider, kin, c).depth_m, 0.0);  // the start is free
  const double r = sc->robot.chassis.footprint_radius_m;
  c[0] = bed.center.x() - 0.5 * bed.extent.x() - r - 0.05;  // the chassis just clear of the bed's foot end
  c[1] = bed.center.y();
  c[2] = 0.0;  // facing the bed
  c.tail<kNumJoints>() << 0.0, 1.2, 0.0, 0.3, 0.0, 0.0, 0.0;  // shoulder forward: the arm reaches over the bed
  const SimContact arm = sim_contact(*sc, collider, kin, c);
  EXPECT_GT(arm.depth_m, 0.0);
  EXPECT_EQ(arm.what, "the arm into the bed");
}

}  // namespace
}  // namespace opo
