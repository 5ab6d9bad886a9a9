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
  EXPECT_NE(error_for(with(bundled(), "wall_height_m: 2.5", "wall_height_m: -2.5")).find("room.wall_height_m: must be in (0, 100] m, got -2.5"), std::string::npos);
  const std::string e = error_for(with(bundled(), "name: bed_only", "name: bed_only\nnmae: x"));
  EXPECT_NE(e.find(".test_scene.yaml:3:"), std::string::npos) << e;
}

}  // namespace
}  // namespace opo

namespace opo {
namespace {

// An L-shaped room: the 6 x 5 m rectangle without its (x > 1, y > 0) quarter, given clockwise.
std::string l_shaped(const std::string& bed_xyz, const std::string& start) {
  return "name: l_room\nroom: {polygon: [[-3, -2.5], [-3, 2.5], [1, 2.5], [1, 0], [3, 0], [3, -2.5]], wall_height_m: 2.5}\n"
         "objects:\n  - {id: bed, label: bed, mesh: meshes/aws_Bed_01/aws_Bed_01_visual.DAE, xyz: " + bed_xyz +
         ", yaw_rad: 0.0}\nrobot: {config: robot/config/wam_diffdrive.yaml, start: " + start + "}\n";
}

Result<Scene> load_text(const std::string& yaml_text) {
  const fs::path p = fs::path(OPO_DATASETS_DIR) / "scenes" / ".test_polygon_scene.yaml";
  { std::ofstream(p) << yaml_text; }
  auto r = load_scene(p.string());
  fs::remove(p);
  return r;
}

TEST(Scene, APolygonRoomHasWallsOnEveryEdgeAndKeepsObjectsAndStartInside) {
  auto sc = load_text(l_shaped("[-1.2, 0.0, 0.0]", "[2.0, -1.5, 1.5708]"));
  ASSERT_TRUE(sc.is_ok()) << sc.status().message();
  EXPECT_FALSE(sc->room_is_rectangle);
  EXPECT_EQ(sc->room_min, Eigen::Vector2d(-3, -2.5));
  EXPECT_EQ(sc->room_max, Eigen::Vector2d(3, 2.5));
  EXPECT_TRUE(sc->in_room({2.0, -1.0}));
  EXPECT_FALSE(sc->in_room({2.0, 1.0}));  // the missing quarter
  EXPECT_TRUE(sc->in_room({1.0, 1.0}));   // on the inner wall
  // A camera in the lower right wing looking up (+y) sees the inner wall 1.5 m away, where a
  // rectangular room would have its wall at 4 m.
  constexpr double kWallTol_m = 0.02;
  Renderer r;
  r.add_mesh(sc->room_mesh(), 0);
  r.commit();
  const PinholeCamera K{525, 525, 319.5, 239.5, 640, 480};
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 1, 0, 0, 0, 0, 1, 0, -1, 0;  // camera z along world +y, camera y down
  T.translation() = Eigen::Vector3d(2.0, -1.5, 1.2);
  const RenderOutput out = r.render(K, T);
  EXPECT_NEAR(out.depth_m[240 * 640 + 320], 1.5, kWallTol_m);
  // Objects and the start in the missing quarter are outside the room.
  auto bad_object = load_text(l_shaped("[2.0, 1.3, 0.0]", "[-2.2, -1.8, 0.0]"));
  ASSERT_FALSE(bad_object.is_ok());
  EXPECT_NE(bad_object.status().message().find("reaches outside the room"), std::string::npos) << bad_object.status().message();
  auto bad_start = load_text(l_shaped("[-1.2, 0.0, 0.0]", "[2.0, 1.5, 0.0]"));
  ASSERT_FALSE(bad_start.is_ok());
  EXPECT_NE(bad_start.status().message().find("the start pose is outside the room"), std::string::npos);
}

TEST(Scene, BadPolygonsNameTheProblem) {
  const std::string bowtie = "room: {polygon: [[-3, -2], [3, 2], [3, -2], [-3, 2]]}";
  const std::string tiny_edge = "room: {polygon: [[-3, -2], [3, -2], [3, 2], [3, 2.05], [-3, 2]]}";
  const std::string both = "room: {min: [-3, -2], max: [3, 2], polygon: [[-3, -2], [3, -2], [3, 2]]}";
  const std::string base = bundled();
  const std::string rect = "room: {min: [-3.0, -2.5], max: [3.0, 2.5], wall_height_m: 2.5}";
  EXPECT_NE(error_for(with(base, rect, bowtie)).find("the polygon crosses itself"), std::string::npos);
  EXPECT_NE(error_for(with(base, rect, tiny_edge)).find("room.polygon[2]: the edge to the next vertex is shorter than 0.1 m"),
            std::string::npos);
  EXPECT_NE(error_for(with(base, rect, both)).find("either polygon or min and max"), std::string::npos);
}

}  // namespace
}  // namespace opo

#include "opo/sim/scene_check.h"

namespace opo {
namespace {

TEST(SceneCheck, TheBundledScenesAreValid) {
  for (const char* name : {"bedroom", "living_room", "suv", "bed_only"}) {
    auto sc = load_scene(std::string(OPO_DATASETS_DIR) + "/scenes/" + name + ".yaml");
    ASSERT_TRUE(sc.is_ok()) << sc.status().message();
    const Status s = check_scene(*sc);
    EXPECT_TRUE(s.is_ok()) << name << ": " << s.message();
  }
}

TEST(SceneCheck, BrokenScenesNameTheRuleAndTheObject) {
  const std::string chair = "  - {id: chair, label: chair, mesh: meshes/aws_ChairA_01/aws_ChairA_01_visual.DAE, xyz: ";
  const std::string base = bundled();  // bed_only: the bed at (0.5, 0), the start at (-2.2, -1.8)
  const std::string robot_line = "robot: {config:";
  auto check = [](const std::string& text) {
    auto sc = load_text(text);
    EXPECT_TRUE(sc.is_ok()) << sc.status().message();
    return sc.is_ok() ? check_scene(*sc).message() : std::string();
  };
  // A chair inside the bed.
  EXPECT_NE(check(with(base, robot_line, chair + "[0.5, 0.0, 0.0], yaw_rad: 0.3}\n" + robot_line))
                .find("objects 'bed' and 'chair' overlap"),
            std::string::npos);
  // The start a hand's width from a wall: the chassis has no clearance.
  EXPECT_NE(check(with(base, "start: [-2.2, -1.8, -0.9]", "start: [-2.65, -1.8, -0.9]")).find("the start pose leaves"),
            std::string::npos);
  // Two rooms joined by a corridor narrower than the chassis: the chair in the far room.
  const std::string two_rooms =
      "name: two_rooms\nroom: {polygon: [[-3, -2.5], [0, -2.5], [0, -0.2], [1, -0.2], [1, -2.5], [4, -2.5], [4, 2.5], "
      "[1, 2.5], [1, 0.2], [0, 0.2], [0, 2.5], [-3, 2.5]]}\nobjects:\n" + chair +
      "[3.0, 0.0, 0.0], yaw_rad: 0.0}\nrobot: {config: robot/config/wam_diffdrive.yaml, start: [-1.5, 0.0, 0.0]}\n";
  const std::string e = check(two_rooms);
  EXPECT_NE(e.find("object 'chair' (cluster 'chair') is not reachable"), std::string::npos) << e;
}

}  // namespace
}  // namespace opo
