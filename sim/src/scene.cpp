#include "opo/sim/scene.h"

#include <filesystem>

#include "opo/core/geometry.h"
#include "opo/core/io.h"
#include "opo/core/yaml.h"

namespace opo {
namespace {

namespace fs = std::filesystem;

std::string resolve(const fs::path& scene_dir, const std::string& rel) {
  if (fs::path(rel).is_absolute()) return rel;
  fs::path dir = scene_dir;
  for (int up = 0; up < 3; ++up) {
    if (fs::exists(dir / rel)) return (dir / rel).lexically_normal().string();
    dir = dir.parent_path();
  }
  return "";
}

}  // namespace

TriangleMesh Scene::room_mesh() const {
  const float t = 0.1f, h = static_cast<float>(wall_height_m);
  const Eigen::Vector2f lo = room_min.cast<float>(), hi = room_max.cast<float>();
  TriangleMesh m = TriangleMesh::box({lo.x(), lo.y(), -t}, {hi.x(), hi.y(), 0});
  m.append(TriangleMesh::box({lo.x() - t, lo.y(), 0}, {lo.x(), hi.y(), h}));
  m.append(TriangleMesh::box({hi.x(), lo.y(), 0}, {hi.x() + t, hi.y(), h}));
  m.append(TriangleMesh::box({lo.x(), lo.y() - t, 0}, {hi.x(), lo.y(), h}));
  m.append(TriangleMesh::box({lo.x(), hi.y(), 0}, {hi.x(), hi.y() + t, h}));
  return m;
}

Result<Scene> load_scene(const std::string& path) {
  auto text = read_text_file(path);
  if (!text) return Status(text.status().code(), "scene: " + text.status().message());
  const fs::path dir = fs::path(path).parent_path();
  try {
    const yaml::Reader r = yaml::Reader::parse(*text, path);
    r.expect_map({"name", "room", "objects", "robot"});
    Scene sc;
    sc.name = r.get_string("name");
    const yaml::Reader room = r.child("room");
    room.expect_map({"min", "max", "wall_height_m"});
    const auto mn = room.child("min").as_doubles(2), mx = room.child("max").as_doubles(2);
    sc.room_min = {mn[0], mn[1]};
    sc.room_max = {mx[0], mx[1]};
    if (!(sc.room_max.x() > sc.room_min.x() && sc.room_max.y() > sc.room_min.y())) room.fail("max must exceed min");
    sc.wall_height_m = room.get_double("wall_height_m", 2.5);
    const yaml::Reader objs = r.child("objects");
    objs.expect_sequence(1);
    for (std::size_t i = 0; i < objs.size(); ++i) {
      const yaml::Reader o = objs.at(i);
      o.expect_map({"id", "label", "mesh", "xyz", "yaw_rad", "scale", "cluster"});
      SceneObject so;
      so.id = o.get_string("id");
      so.label = o.get_string("label", so.id);
      so.cluster = o.get_string("cluster", so.id);
      const std::string mesh_rel = o.get_string("mesh");
      so.mesh_path = resolve(dir, mesh_rel);
      if (so.mesh_path.empty()) o.child("mesh").fail("mesh '" + mesh_rel + "' not found next to the scene or above it");
      so.xyz = o.child("xyz").as_vector3();
      so.yaw_rad = o.get_double("yaw_rad", 0.0);
      so.scale = o.get_double("scale", 1.0);
      if (!(so.scale > 0)) o.child("scale").fail("scale must be positive");
      for (const auto& prev : sc.objects)
        if (prev.id == so.id) o.child("id").fail("duplicate object id '" + so.id + "'");
      auto mesh = load_mesh(so.mesh_path);
      if (!mesh) o.child("mesh").fail(mesh.status().message());
      TriangleMesh local = mesh->transformed(Eigen::Isometry3d::Identity(), so.scale);
      so.truth = mesh_box(local, so.xyz, so.yaw_rad);
      so.truth_equivalent_yaws_rad = mesh_equivalent_yaws(local, so.yaw_rad);
      so.mesh_world = local.transformed(se2_to_se3(so.xyz.x(), so.xyz.y(), so.yaw_rad) *
                                        Eigen::Translation3d(0, 0, so.xyz.z()));
      for (const auto& c : so.truth.corners()) {
        if (c.x() < sc.room_min.x() - 1e-6 || c.y() < sc.room_min.y() - 1e-6 || c.x() > sc.room_max.x() + 1e-6 ||
            c.y() > sc.room_max.y() + 1e-6) {
          o.child("xyz").fail("object '" + so.id + "' reaches outside the room");
        }
      }
      sc.objects.push_back(std::move(so));
    }
    const yaml::Reader rob = r.child("robot");
    rob.expect_map({"config", "start", "joints"});
    const std::string cfg_rel = rob.get_string("config");
    sc.robot_config_path = resolve(dir, cfg_rel);
    if (sc.robot_config_path.empty()) rob.child("config").fail("robot config '" + cfg_rel + "' not found");
    auto robot = load_robot_yaml(sc.robot_config_path);
    if (!robot) rob.child("config").fail(robot.status().message());
    sc.robot = *robot;
    sc.start = rob.child("start").as_vector3();
    if (rob.has("joints")) {
      const auto j = rob.child("joints").as_doubles(kNumJoints);
      for (int k = 0; k < kNumJoints; ++k) sc.start_joints[k] = j[k];
      if (!sc.robot.within_joint_limits(sc.start_joints)) rob.child("joints").fail("outside the joint limits");
    } else {
      sc.start_joints << kPi / 2, 0, 0, 0.3, 0, 0, 0;
    }
    const Eigen::Vector3d base(sc.start.x(), sc.start.y(), 0.15);
    for (const auto& so : sc.objects) {
      if (so.truth.signed_distance(base) < sc.robot.chassis.footprint_radius_m) {
        rob.child("start").fail("the start pose puts the chassis inside object '" + so.id + "'");
      }
    }
    if (sc.start.x() < sc.room_min.x() || sc.start.y() < sc.room_min.y() || sc.start.x() > sc.room_max.x() ||
        sc.start.y() > sc.room_max.y()) {
      rob.child("start").fail("the start pose is outside the room");
    }
    return sc;
  } catch (const yaml::ConfigError& e) {
    return Status::parse_error(e.what());
  }
}

}  // namespace opo
