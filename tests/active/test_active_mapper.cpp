// ActiveMapper against a fake Robot: two boxes in an empty world, depth ray-cast analytically,
// the robot localised (it reports its true pose). The loop must look around first, then observe
// the nearer cluster, then the farther one, and stop when both are explored.
#include "opo/active/active_mapper.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>

#include "opo/core/geometry.h"
#include "opo/robot/robot_model.h"

namespace opo {
namespace {

constexpr double kTurnTol_rad = 1e-9;  // the look-around is an exact turn in place
constexpr double kPoseTol_m = 1e-9;

struct Box {
  Eigen::Vector3d lo, hi;
  std::string label;
};

// Executes every `stride`-th state exactly, and renders the boxes' depth and instance masks.
class FakeRobot : public Robot {
 public:
  FakeRobot(const RobotModel& model, const std::vector<Box>& boxes, const RobotConfig& start)
      : kin_(std::make_shared<Kinematics>(model)), camera_(model.camera.intrinsics), boxes_(boxes), current_(start) {}

  std::shared_ptr<const Kinematics> kinematics() const override { return kin_; }
  const PinholeCamera& camera() const override { return camera_; }
  JointVector joints() const override { return current_.tail<kNumJoints>(); }
  Eigen::Vector3d chassis_pose() const override { return current_.head<3>(); }
  bool localised() const override { return true; }

  Result<Execution> execute(const Trajectory& traj, const Eigen::Vector3d& planned_from, double,
                            const RobotFrameHandler& on_frame) override {
    executions.push_back(traj);
    planned_from_.push_back(planned_from);
    Execution out;
    executed_configs.emplace_back();
    std::vector<std::size_t> executed;
    for (std::size_t i = 0; i < traj.states.size(); i += kStride) executed.push_back(i);
    if (!executed.empty() && executed.back() + 1 != traj.states.size()) executed.push_back(traj.states.size() - 1);
    for (std::size_t i : executed) {
      RobotConfig q = state_config(traj.states[i]);
      if (executions.size() > 1) q[2] += yaw_offset_rad;  // the chassis does not follow the plan
      out.chassis_path_length_m += (q.head<2>() - current_.head<2>()).norm();
      current_ = q;
      executed_configs.back().push_back(q);
      RobotFrame f;
      f.rgbd = render(kin_->camera_pose(q), clock_);
      f.T_world_camera_odom = f.rgbd.T_world_camera;
      f.trajectory_index = static_cast<double>(i);
      clock_ += 0.1;
      ++out.frames;
      auto reply = on_frame(f);
      if (!reply) return reply.status();
      if (*reply == FrameReply::kStop) {
        out.stopped = true;
        break;
      }
      if (contact && executions.size() == contact->execution && out.frames == contact->after_frames) {
        out.contact = "the arm into the wall";
        out.contact_config = q;
        out.contact_point = contact->point;
        out.contact_normal = contact->normal;
        break;
      }
    }
    out.execution_time_s = 0.1 * out.frames;
    ends.push_back(current_.head<3>());
    return out;
  }

  std::vector<Trajectory> executions;
  std::vector<Eigen::Vector3d> planned_from_;
  std::vector<Eigen::Vector3d> ends;  // where each execution left the chassis
  std::vector<std::vector<RobotConfig>> executed_configs;  // per execution, what the robot did
  double yaw_offset_rad = 0.0;        // added to every executed yaw after the look-around
  std::vector<Box> appearing;         // boxes that stand in the world from the second execution on
  struct Contact {
    std::size_t execution;  // 1-based: the look-around is 1
    int after_frames;
    Eigen::Vector3d point, normal;
  };
  std::optional<Contact> contact;  // reported by that execution after that many frames

 private:
  static constexpr std::size_t kStride = 3;

  RgbdFrame render(const Eigen::Isometry3d& T_wc, double t) const {
    const PinholeCamera& K = camera_;
    RgbdFrame f;
    f.timestamp_s = t;
    f.T_world_camera = T_wc;
    f.depth.width = f.color.width = K.width;
    f.depth.height = f.color.height = K.height;
    const std::size_t n = static_cast<std::size_t>(K.width) * K.height;
    f.depth.depth_m.assign(n, 0.0f);
    f.color.rgb.assign(3 * n, 128);
    f.instance_mask.assign(n, 0);
    f.instance_labels.push_back("");
    std::vector<Box> boxes = boxes_;
    if (executions.size() > 1) boxes.insert(boxes.end(), appearing.begin(), appearing.end());
    for (const Box& b : boxes) f.instance_labels.push_back(b.label);
    const Eigen::Vector3d o = T_wc.translation();
    for (int v = 0; v < K.height; ++v) {
      for (int u = 0; u < K.width; ++u) {
        const Eigen::Vector3d d_cam((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);
        const Eigen::Vector3d d = T_wc.linear() * d_cam;
        double best = std::numeric_limits<double>::infinity();
        int id = 0;
        for (std::size_t k = 0; k < boxes.size(); ++k) {
          const double t_hit = hit(boxes[k], o, d);
          if (t_hit < best) {
            best = t_hit;
            id = static_cast<int>(k) + 1;
          }
        }
        if (id == 0 || best > 8.0) continue;
        const std::size_t i = static_cast<std::size_t>(v) * K.width + u;
        f.depth.depth_m[i] = static_cast<float>(best);  // d_cam.z = 1: the ray parameter is the depth
        f.instance_mask[i] = static_cast<std::uint16_t>(id);
      }
    }
    return f;
  }

  // Slab test: the entry parameter of the ray o + t d into the box, or infinity.
  static double hit(const Box& b, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
    double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
      if (std::abs(d[a]) < 1e-12) {
        if (o[a] < b.lo[a] || o[a] > b.hi[a]) return t1;
        continue;
      }
      double ta = (b.lo[a] - o[a]) / d[a], tb = (b.hi[a] - o[a]) / d[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    return t0 <= t1 && t0 > 0.1 ? t0 : std::numeric_limits<double>::infinity();
  }

  std::shared_ptr<Kinematics> kin_;
  PinholeCamera camera_;
  std::vector<Box> boxes_;
  RobotConfig current_;
  double clock_ = 0.0;
};

// The shared setup: the arm's look posture at the origin, a shorter plan, the room's box, and
// mapping with the poses the frames bring.
RobotConfig look_start() {
  RobotConfig start = RobotConfig::Zero();
  start[3] = 1.5707963;
  start[6] = 0.3;
  return start;
}
PlannerConfig quick_planner() {
  PlannerConfig planner;
  planner.num_states = 120;
  return planner;
}
Workspace test_workspace() {
  Workspace ws;
  ws.min = Eigen::Vector3d(-6, -4, -0.2);
  ws.max = Eigen::Vector3d(5, 4, 2.8);
  return ws;
}
ObjectSlamConfig given_poses() {
  ObjectSlamConfig c;
  c.track = false;  // the frames bring their poses
  return c;
}

// The loop for one target, after the shorter look-around.
ActiveConfig one_target() {
  ActiveConfig c;
  c.look_around_states = 37;
  c.max_targets = 1;
  return c;
}

TEST(ActiveMapper, LooksAroundThenObservesTheNearerClusterFirstAndStops) {
  auto model = load_robot_yaml(std::string(OPO_SOURCE_DIR) + "/robot/config/wam_diffdrive.yaml");
  ASSERT_TRUE(model.is_ok()) << model.status().message();
  const std::vector<Box> boxes = {{{1.7, -0.3, 0.0}, {2.3, 0.3, 0.8}, "near_box"},
                                  {{-3.8, -0.3, 0.0}, {-3.2, 0.3, 0.8}, "far_box"}};
  const RobotConfig start = look_start();
  FakeRobot robot(*model, boxes, start);
  ObjectSlam slam(given_poses());
  ActiveConfig cfg;
  cfg.look_around_states = 37;
  const PlannerConfig planner = quick_planner();
  const Workspace ws = test_workspace();
  int sunk = 0;
  ActiveMapper mapper(robot, slam, cfg, planner, ws, nullptr, [&](const RgbdFrame&, const ActiveFrame&) {
    ++sunk;
    return Status::ok();
  });
  auto run = mapper.run();
  ASSERT_TRUE(run.is_ok()) << run.status().message();

  // 1. The look-around: a full turn in place from the start, planned from the start.
  ASSERT_GE(robot.executions.size(), 1u);
  const Trajectory& look = robot.executions[0];
  ASSERT_EQ(look.size(), 37);
  EXPECT_NEAR(state_config(look.states[36])[2] - state_config(look.states[0])[2], cfg.look_around_turn_rad, kTurnTol_rad);
  EXPECT_NEAR((state_config(look.states[36]).head<2>() - start.head<2>()).norm(), 0.0, kPoseTol_m);
  EXPECT_NEAR((robot.planned_from_[0] - start.head<3>()).norm(), 0.0, kPoseTol_m);

  // 2. One round per cluster, nearest first, each planned from where the robot then was; then it stops.
  ASSERT_EQ(run->targets.size(), 2u);
  ASSERT_EQ(robot.executions.size(), 3u);
  for (const ActiveTarget& t : run->targets) EXPECT_TRUE(t.planned) << t.status;
  EXPECT_GT(run->targets[0].cluster_box.center.x(), 0.0);  // the near box at x = 2
  EXPECT_LT(run->targets[1].cluster_box.center.x(), 0.0);  // the far box at x = -3.5
  const Eigen::Vector3d end_first = state_config(robot.executions[1].states.back()).head<3>();
  EXPECT_NEAR((robot.planned_from_[2] - end_first).norm(), 0.0, kPoseTol_m);  // localised: its own pose
  for (const ActiveTarget& t : run->targets) EXPECT_EQ(t.replans, 0);  // followed exactly: nothing to replan

  // 3. Every frame went through the SLAM and the sink, in order, with its phase and round.
  EXPECT_EQ(static_cast<int>(run->frames.size()), sunk);
  EXPECT_EQ(slam.counters().frames, sunk);
  EXPECT_EQ(run->frames.front().phase, ActivePhase::kLookAround);
  EXPECT_EQ(run->frames.back().phase, ActivePhase::kObservation);
  EXPECT_EQ(run->frames.back().round, 1);
  EXPECT_EQ(run->frames.front().tracking_status, "true_pose");
  for (std::size_t i = 1; i < run->frames.size(); ++i) EXPECT_GT(run->frames[i].t_s, run->frames[i - 1].t_s);

  // 4. The map holds both objects, labelled by the masks' classes.
  ASSERT_EQ(slam.objects().objects().size(), 2u);
  std::vector<std::string> labels;
  for (const auto& o : slam.objects().objects()) labels.push_back(o.label);
  EXPECT_NE(std::find(labels.begin(), labels.end(), "near_box"), labels.end());
  EXPECT_NE(std::find(labels.begin(), labels.end(), "far_box"), labels.end());
}

// A chassis that executes its plans turned a quarter turn away from them: the camera loses the
// target, and the loop stops the plan and plans again from where the robot stands, at most
// max_replans_per_target times per target.
TEST(ActiveMapper, ReplansWhenTheCameraLosesTheTarget) {
  auto model = load_robot_yaml(std::string(OPO_SOURCE_DIR) + "/robot/config/wam_diffdrive.yaml");
  ASSERT_TRUE(model.is_ok()) << model.status().message();
  const std::vector<Box> boxes = {{{1.7, -0.3, 0.0}, {2.3, 0.3, 0.8}, "near_box"}};
  const RobotConfig start = look_start();
  FakeRobot robot(*model, boxes, start);
  robot.yaw_offset_rad = 1.5707963;
  ObjectSlam slam(given_poses());
  ActiveConfig cfg = one_target();
  cfg.max_replans_per_target = 2;
  const PlannerConfig planner = quick_planner();
  const Workspace ws = test_workspace();
  ActiveMapper mapper(robot, slam, cfg, planner, ws);
  auto run = mapper.run();
  ASSERT_TRUE(run.is_ok()) << run.status().message();
  ASSERT_EQ(run->targets.size(), 1u);
  const ActiveTarget& t = run->targets[0];
  EXPECT_TRUE(t.planned) << t.status;
  EXPECT_EQ(t.replans, cfg.max_replans_per_target);
  ASSERT_EQ(t.replan_reasons.size(), static_cast<std::size_t>(t.replans));
  for (const std::string& r : t.replan_reasons) EXPECT_NE(r.find("lost the target"), std::string::npos) << r;
  // The look-around, then one execution per plan: each replan from where the last one stopped,
  // short of its end; the last plan runs to its end.
  ASSERT_EQ(robot.executions.size(), 1u + 1u + static_cast<std::size_t>(cfg.max_replans_per_target));
  for (std::size_t k = 2; k < robot.executions.size(); ++k) {
    EXPECT_NEAR((robot.planned_from_[k] - robot.ends[k - 1]).norm(), 0.0, kPoseTol_m) << "plan " << k;
    const RobotConfig planned_end = state_config(robot.executions[k - 1].states.back());
    EXPECT_GT((planned_end.head<2>() - robot.ends[k - 1].head<2>()).norm(), 0.1) << "plan " << k - 1 << " ran to its end";
  }
  EXPECT_GT(t.frames, 0);
}

// A tall box appears behind the target once the look-around is over, across the plan's path.
// The camera maps it from the first observation frames; with no replans allowed the loop stops
// the plan short of it, and the robot never touches it.
TEST(ActiveMapper, WithNoReplansLeftAPlanStopsShortOfWhatItNewlyMapped) {
  auto model = load_robot_yaml(std::string(OPO_SOURCE_DIR) + "/robot/config/wam_diffdrive.yaml");
  ASSERT_TRUE(model.is_ok()) << model.status().message();
  const std::vector<Box> boxes = {{{1.7, -0.3, 0.0}, {2.3, 0.3, 0.8}, "near_box"}};
  const RobotConfig start = look_start();
  FakeRobot robot(*model, boxes, start);
  const Box blocker{{3.35, -0.25, 0.0}, {3.85, 0.25, 1.6}, "cabinet"};
  robot.appearing = {blocker};
  ObjectSlam slam(given_poses());
  ActiveConfig cfg = one_target();
  cfg.max_replans_per_target = 0;
  const PlannerConfig planner = quick_planner();
  ActiveMapper mapper(robot, slam, cfg, planner, test_workspace());
  auto run = mapper.run();
  ASSERT_TRUE(run.is_ok()) << run.status().message();
  ASSERT_EQ(run->targets.size(), 1u);
  const ActiveTarget& t = run->targets[0];
  EXPECT_EQ(t.replans, 0);
  EXPECT_EQ(t.status.rfind("stopped: newly mapped occupied space blocks the plan", 0), 0u) << t.status;
  EXPECT_TRUE(t.contact.empty());
  ASSERT_EQ(robot.executions.size(), 2u);
  // The plan would have gone through the box; what was executed keeps every sphere out of it.
  const Kinematics kin(*model);
  auto deepest = [&](const RobotConfig& q) {
    const KinematicState ks = kin.compute(q);
    double depth = -1e9;
    for (std::size_t k = 0; k < ks.sphere_centers_world.size(); ++k) {
      const Eigen::Vector3d c = ks.sphere_centers_world[k];
      const Eigen::Vector3d nearest = c.cwiseMax(blocker.lo).cwiseMin(blocker.hi);
      depth = std::max(depth, model->spheres[k].radius_m - (c - nearest).norm());
    }
    return depth;
  };
  double planned = -1e9, executed = -1e9;
  for (const StateVector& st : robot.executions[1].states) planned = std::max(planned, deepest(state_config(st)));
  for (const RobotConfig& q : robot.executed_configs[1]) executed = std::max(executed, deepest(q));
  EXPECT_GT(planned, 0.0);
  EXPECT_LT(executed, 0.0);
}

// A contact the robot reports (a wall behind the arm that the camera never saw) is mapped: its
// patch is occupied in the OctoMap, and the next target's plan keeps every sphere out of it
// where, without the contact, it passes through.
TEST(ActiveMapper, AContactIsMappedAndTheNextPlanKeepsClearOfIt) {
  auto model = load_robot_yaml(std::string(OPO_SOURCE_DIR) + "/robot/config/wam_diffdrive.yaml");
  ASSERT_TRUE(model.is_ok()) << model.status().message();
  const std::vector<Box> boxes = {{{1.7, -0.3, 0.0}, {2.3, 0.3, 0.8}, "near_box"},
                                  {{-3.8, -0.3, 0.0}, {-3.2, 0.3, 0.8}, "far_box"}};
  ActiveConfig cfg;
  cfg.look_around_states = 37;
  const PlannerConfig planner = quick_planner();
  const Kinematics kin(*model);
  auto run = [&](std::optional<FakeRobot::Contact> contact, ObjectSlam* slam) {
    FakeRobot robot(*model, boxes, look_start());
    robot.contact = contact;
    ActiveMapper mapper(robot, *slam, cfg, planner, test_workspace());
    auto r = mapper.run();
    EXPECT_TRUE(r.is_ok()) << r.status().message();
    return robot.executions;
  };
  // Without a contact: the far box's plan (the third execution), and a chassis state of its loop.
  ObjectSlam slam_free(given_poses());
  const std::vector<Trajectory> free_run = run(std::nullopt, &slam_free);
  ASSERT_EQ(free_run.size(), 3u);
  const Trajectory& far_plan = free_run[2];
  const Eigen::Vector2d far_centre(-3.5, 0.0);
  const StateVector& mid = far_plan.states[far_plan.states.size() / 2];
  const Eigen::Vector2d on_loop(mid[0], mid[1]);
  // The felt wall: a vertical patch across the loop there, facing the box.
  const Eigen::Vector2d in2 = (far_centre - on_loop).normalized();
  const Eigen::Vector3d normal(in2.x(), in2.y(), 0.0);
  constexpr double kContactHeightM = 0.6;
  const Eigen::Vector3d point(on_loop.x(), on_loop.y(), kContactHeightM);
  // The patch's voxels, as the mapper marks them, for the clearance checks.
  auto patch_clearance = [&](const Trajectory& t) {
    double worst = 1e9;
    const double r = cfg.contact_patch_radius_m, step = 0.025;
    const Eigen::Vector3d a = normal.unitOrthogonal(), b = normal.cross(a);
    for (const StateVector& st : t.states) {
      const KinematicState ks = kin.compute(state_config(st));
      for (std::size_t k = 0; k < ks.sphere_centers_world.size(); ++k)
        for (double i = -r; i <= r; i += step)
          for (double j = -r; j <= r; j += step) {
            if (std::hypot(i, j) > r) continue;
            const Eigen::Vector3d p = point + i * a + j * b;
            worst = std::min(worst, (ks.sphere_centers_world[k] - p).norm() - model->spheres[k].radius_m);
          }
    }
    return worst;
  };
  ASSERT_LT(patch_clearance(far_plan), 0.0) << "the test needs the free run's plan through the patch";
  // The contact, reported three frames into the near box's plan.
  ObjectSlam slam(given_poses());
  const std::vector<Trajectory> touched = run(FakeRobot::Contact{2, 3, point, normal}, &slam);
  const Eigen::Vector3d inside = point - 0.025 * normal;
  EXPECT_EQ(slam.octomap().query(inside), 1);
  ASSERT_EQ(touched.size(), 3u);
  EXPECT_GT(patch_clearance(touched[2]), 0.0);
}

}  // namespace
}  // namespace opo
