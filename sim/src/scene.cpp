#include "opo/sim/scene.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include "opo/core/geometry.h"
#include "opo/core/io.h"
#include "opo/core/yaml.h"

namespace opo {
namespace {

namespace fs = std::filesystem;

// Proper crossing of segments ab and cd (touching at an end does not count).
bool segments_cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c, const Eigen::Vector2d& d) {
  auto side = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& r) {
    const double z = (q - p).x() * (r - p).y() - (q - p).y() * (r - p).x();
    return (z > 1e-12) - (z < -1e-12);
  };
  return side(a, b, c) * side(a, b, d) < 0 && side(c, d, a) * side(c, d, b) < 0;
}

// room: {min: [x, y], max: [x, y]} (a rectangle) or {polygon: [[x, y], ...]} (a simple polygon,
// either orientation; stored counter-clockwise), plus wall_height_m.
void read_room_outline(const yaml::Reader& room, Scene* sc) {
  room.expect_map({"min", "max", "polygon", "wall_height_m"});
  if (room.has("polygon")) {
    if (room.has("min") || room.has("max")) room.fail("give either polygon or min and max, not both");
    const yaml::Reader poly = room.child("polygon");
    poly.expect_sequence(3);
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const auto v = poly.at(i).as_doubles(2);
      sc->room_polygon.emplace_back(v[0], v[1]);
    }
    const auto& P = sc->room_polygon;
    const std::size_t n = P.size();
    double area2 = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d& a = P[i];
      const Eigen::Vector2d& b = P[(i + 1) % n];
      area2 += a.x() * b.y() - b.x() * a.y();
      if ((b - a).norm() < 0.1) poly.at(i).fail("the edge to the next vertex is shorter than 0.1 m");
      for (std::size_t j = i + 2; j < n; ++j) {
        if (i == 0 && j == n - 1) continue;  // neighbours through the closing edge
        if (segments_cross(a, b, P[j], P[(j + 1) % n])) poly.fail("the polygon crosses itself (edges " +
                                                                  std::to_string(i) + " and " + std::to_string(j) + ")");
      }
    }
    if (std::abs(area2) < 1e-6) poly.fail("the polygon has no area");
    if (area2 < 0) std::reverse(sc->room_polygon.begin(), sc->room_polygon.end());
    sc->room_is_rectangle = false;
    sc->room_min = sc->room_max = P.front();
    for (const Eigen::Vector2d& v : P) {
      sc->room_min = sc->room_min.cwiseMin(v);
      sc->room_max = sc->room_max.cwiseMax(v);
    }
    return;
  }
  const auto mn = room.child("min").as_doubles(2), mx = room.child("max").as_doubles(2);
  sc->room_min = {mn[0], mn[1]};
  sc->room_max = {mx[0], mx[1]};
  if (!(sc->room_max.x() > sc->room_min.x() && sc->room_max.y() > sc->room_min.y())) room.fail("max must exceed min");
  sc->room_polygon = {sc->room_min, {sc->room_max.x(), sc->room_min.y()}, sc->room_max, {sc->room_min.x(), sc->room_max.y()}};
}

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
  if (room_is_rectangle) {
    m.append(TriangleMesh::box({lo.x() - t, lo.y(), 0}, {lo.x(), hi.y(), h}));
    m.append(TriangleMesh::box({hi.x(), lo.y(), 0}, {hi.x() + t, hi.y(), h}));
    m.append(TriangleMesh::box({lo.x(), lo.y() - t, 0}, {hi.x(), lo.y(), h}));
    m.append(TriangleMesh::box({lo.x(), hi.y(), 0}, {hi.x(), hi.y() + t, h}));
    return m;
  }
  // A slab outside every edge (counter-clockwise: outside is to the right), long enough to close
  // the corners.
  for (std::size_t i = 0; i < room_polygon.size(); ++i) {
    const Eigen::Vector2d a = room_polygon[i], b = room_polygon[(i + 1) % room_polygon.size()];
    const double len = (b - a).norm();
    const TriangleMesh slab = TriangleMesh::box({-t, -t, 0}, {static_cast<float>(len) + t, 0, h});
    m.append(slab.transformed(se2_to_se3(a.x(), a.y(), std::atan2(b.y() - a.y(), b.x() - a.x()))));
  }
  return m;
}

double Scene::distance_to_walls(const Eigen::Vector2d& p) const {
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < room_polygon.size(); ++i) {
    const Eigen::Vector2d a = room_polygon[i], ab = room_polygon[(i + 1) % room_polygon.size()] - a;
    const double u = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    d = std::min(d, (a + u * ab - p).norm());
  }
  return d;
}

bool Scene::in_room(const Eigen::Vector2d& p) const {
  constexpr double kOnEdge_m = 1e-6;
  if (distance_to_walls(p) <= kOnEdge_m) return true;
  bool inside = false;  // crossings of a ray towards -x
  for (std::size_t i = 0, j = room_polygon.size() - 1; i < room_polygon.size(); j = i++) {
    const Eigen::Vector2d& a = room_polygon[i];
    const Eigen::Vector2d& b = room_polygon[j];
    const Eigen::Vector2d ab = b - a;
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < a.x() + (p.y() - a.y()) * ab.x() / ab.y()) inside = !inside;
  }
  return inside;
}

Result<Scene> load_scene(const std::string& path) {
  auto text = read_text_file(path);
  if (!text) return Status(text.status().code(), "scene: " + text.status().message());
  return parse_scene(*text, path, fs::path(path).parent_path().string());
}

Result<Scene> parse_scene(const std::string& text, const std::string& source, const std::string& base_dir) {
  const fs::path dir(base_dir);
  try {
    const yaml::Reader r = yaml::Reader::parse(text, source);
    r.expect_map({"name", "room", "objects", "robot"});
    Scene sc;
    sc.name = r.get_string("name");
    const yaml::Reader room = r.child("room");
    read_room_outline(room, &sc);
    sc.wall_height_m = room.get_double("wall_height_m", 2.5);
    if (!(sc.wall_height_m > 0 && sc.wall_height_m <= 100))
      room.child("wall_height_m").fail("must be in (0, 100] m, got " + format_double(sc.wall_height_m));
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
        const bool outside = sc.room_is_rectangle
                                 ? c.x() < sc.room_min.x() - 1e-6 || c.y() < sc.room_min.y() - 1e-6 ||
                                       c.x() > sc.room_max.x() + 1e-6 || c.y() > sc.room_max.y() + 1e-6
                                 : !sc.in_room(c.head<2>());
        if (outside) o.child("xyz").fail("object '" + so.id + "' reaches outside the room");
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
    if (!sc.in_room(sc.start.head<2>())) rob.child("start").fail("the start pose is outside the room");
    return sc;
  } catch (const yaml::ConfigError& e) {
    return Status::parse_error(e.what());
  }
}

}  // namespace opo
