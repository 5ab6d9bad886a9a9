#include "opo/sim/scene.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "opo/robot/kinematics.h"
#include "opo/sim/renderer.h"

namespace opo {
namespace {

namespace fs = std::filesystem;
const std::string kScene = std::string(OPO_DATASETS_DIR) + "/scenes/bed_only.yaml";

std::string error_for(const std::string& yaml_text) {
  const fs::path p = fs::path(OPO_DATASETS_DIR) / "scenes" / ".test_scene.yaml";
  { std::ofstream(p) << yaml_text; }
  auto r = load_scene(p.string());
  fs::remove(p);
  EXPECT_FALSE(r.is_ok());
  return r.is_ok() ? "" : r.status().message();
}

std::string bundled() {
  std::ifstream in(kScene);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

std::string with(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return pos == std::string::npos ? s : s.replace(pos, from.size(), to);
}

TEST(Scene, BundledSceneLoadsWithTrueBoxes) {
  auto sc = load_scene(kScene);
  ASSERT_TRUE(sc.is_ok()) << sc.status().message();
  ASSERT_EQ(sc->objects.size(), 1u);
  const GravityBox& b = sc->objects[0].truth;
  EXPECT_NEAR(b.extent.z(), 1.26, 0.02);
  EXPECT_NEAR(b.center.z(), 0.63, 0.02);
  EXPECT_EQ(sc->robot.name, "wam_diffdrive");
  // Rendered from the robot's start, the bed is in view.
  Renderer r;
  r.add_mesh(sc->room_mesh(), 0);
  r.add_mesh(sc->objects[0].mesh_world, 1);
  r.commit();
  const Eigen::Isometry3d T = Kinematics(sc->robot).camera_pose((RobotConfig() << sc->start, sc->start_joints).finished());
  const RenderOutput out = r.render(sc->robot.camera.intrinsics, T);
  int bed = 0;
  for (auto l : out.labels) bed += l == 1;
  EXPECT_GT(bed, 1000);
}

TEST(Scene, BadScenesNameTheProblem) {
  EXPECT_NE(error_for(with(bundled(), "meshes/aws_Bed_01/aws_Bed_01_visual.DAE", "meshes/nope.dae")).find("mesh 'meshes/nope.dae' not found"), std::string::npos);
  EXPECT_NE(error_for(with(bundled(), "scale: 1.0,", "scale: 1.0, colour: red,")).find("unknown key 'colour'"), std::string::npos);
  EXPECT_NE(error_for(with(bundled(), "xyz: [0.5, 0.0, 0.0]", "xyz: [2.5, 0.0, 0.0]")).find("reaches outside the room"), std::string::npos);
  EXPECT_NE(error_for(with(bundled(), "start: [-2.2, -1.8, -0.9]", "start: [0.5, 0.0, 0.0]")).find("inside object 'bed'"), std::string::npos);
  const std::string e = error_for(with(bundled(), "name: bed_only", "name: bed_only\nnmae: x"));
  EXPECT_NE(e.find(".test_scene.yaml:3:"), std::string::npos) << e;
}

}  // namespace
}  // namespace opo
