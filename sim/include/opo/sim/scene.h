// Simulator scenes from YAML (schema in docs/simulator.md); unknown keys are errors, every error
// names the file, line and key.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "opo/core/box.h"
#include "opo/robot/robot_model.h"
#include "opo/sim/mesh.h"

namespace opo {

struct SceneObject {
  std::string id, label, cluster;
  std::string mesh_path;  // resolved
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
  double scale = 1.0;
  TriangleMesh mesh_world;  // placed
  GravityBox truth;         // ground-truth gravity-aligned box
  // Yaws at which the mesh's gravity-aligned box is as tight (mesh_equivalent_yaws):
  // rotation errors are measured to the nearest of truth.yaw_rad and these.
  std::vector<double> truth_equivalent_yaws_rad;
};

struct Scene {
  std::string name;
  // The room's floor outline, counter-clockwise: a rectangle given as min / max, or any simple
  // polygon (an L-shape, a room at an angle to the world's axes). Walls stand on every edge.
  std::vector<Eigen::Vector2d> room_polygon;
  bool room_is_rectangle = true;  // given as min / max (axis-aligned)
  Eigen::Vector2d room_min = Eigen::Vector2d::Zero(), room_max = Eigen::Vector2d::Zero();  // bounding box
  double wall_height_m = 2.5;
  std::vector<SceneObject> objects;
  std::string robot_config_path;
  RobotModel robot;
  Eigen::Vector3d start = Eigen::Vector3d::Zero();  // x, y, yaw
  JointVector start_joints = JointVector::Zero();
  // Floor and walls as meshes (instance id 0 when rendered).
  TriangleMesh room_mesh() const;
  // Inside the floor outline (on an edge counts as inside).
  bool in_room(const Eigen::Vector2d& p) const;
  // Distance from p to the nearest wall (edge of the outline).
  double distance_to_walls(const Eigen::Vector2d& p) const;
};

// Relative paths (mesh, robot config) are looked up from the scene file's folder, then its
// parent and grandparent (so datasets/scenes/x.yaml can name meshes/... and robot/config/...).
Result<Scene> load_scene(const std::string& path);
// The same from YAML text; `source` names it in messages, relative paths start at base_dir.
Result<Scene> parse_scene(const std::string& text, const std::string& source, const std::string& base_dir);

}  // namespace opo
