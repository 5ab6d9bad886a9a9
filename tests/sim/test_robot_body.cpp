#include "opo/sim/robot_body.h"

#include <gtest/gtest.h>

#include "opo/planning/plan_metrics.h"
#include "opo/sim/renderer.h"

namespace opo {
namespace {

Kinematics bundled() {
  return Kinematics(load_robot_yaml(std::string(OPO_SOURCE_DIR) + "/robot/config/wam_diffdrive.yaml").value());
}

int robot_pixels(const Kinematics& kin, const RobotConfig& c) {
  Renderer r;
  r.add_mesh(TriangleMesh::box({-5, -5, -0.1f}, {5, 5, 0}), 0);  // floor
  r.add_mesh(robot_body_mesh(kin, c), kRobotLabel);
  r.commit();
  const RenderOutput out = r.render(kin.robot().camera.intrinsics, kin.camera_pose(c));
  int n = 0;
  for (auto l : out.labels) n += l == kRobotLabel;
  return n;
}

bool evaluator_counts_self_observation(const Kinematics& kin, const RobotConfig& c) {
  const KinematicState s = kin.compute(c);
  for (std::size_t k = 0; k < s.sphere_centers_world.size(); ++k)
    if (sphere_in_frustum(kin.robot().camera.intrinsics, s.T_world_camera, s.sphere_centers_world[k],
                          kin.robot().spheres[k].radius_m))
      return true;
  return false;
}

TEST(RobotBody, LookingAtTheOwnBodyProducesRobotPixelsAndIsCounted) {
  const Kinematics kin = bundled();
  // The authors' observation posture: camera to the left, 17 degrees down — no robot in view.
  RobotConfig away = RobotConfig::Zero();
  away[3] = M_PI / 2;
  away[6] = 0.3;
  EXPECT_EQ(robot_pixels(kin, away), 0);
  EXPECT_FALSE(evaluator_counts_self_observation(kin, away));
  // Elbow folded so the camera looks steeply down past the shoulder at the chassis.
  RobotConfig down = away;
  down[4] = 0.9;   // shoulder pitched forward
  down[6] = 2.2;   // elbow folded: the camera turns down and back toward the base
  const int n = robot_pixels(kin, down);
  EXPECT_GT(n, 500) << "robot pixels";
  EXPECT_TRUE(evaluator_counts_self_observation(kin, down));
}

}  // namespace
}  // namespace opo
