#include "opo/sim/scene_check.h"

#include <algorithm>
#include <cmath>
#include <queue>
#include <string>
#include <vector>

#include "opo/core/io.h"

namespace opo {
namespace {

// The footprints of two boxes (oriented rectangles) overlap by more than `tol` and their heights
// overlap: separating-axis test on the four edge normals.
bool boxes_overlap(const GravityBox& a, const GravityBox& b, double tol) {
  const double za0 = a.center.z() - 0.5 * a.extent.z(), za1 = a.center.z() + 0.5 * a.extent.z();
  const double zb0 = b.center.z() - 0.5 * b.extent.z(), zb1 = b.center.z() + 0.5 * b.extent.z();
  if (za1 <= zb0 + tol || zb1 <= za0 + tol) return false;
  const Eigen::Vector2d d = b.center.head<2>() - a.center.head<2>();
  for (const GravityBox* box : {&a, &b}) {
    for (int k = 0; k < 2; ++k) {
      const double yaw = box->yaw_rad + k * 0.5 * M_PI;
      const Eigen::Vector2d axis(std::cos(yaw), std::sin(yaw));
      auto half = [&](const GravityBox& g) {
        const Eigen::Vector2d u(std::cos(g.yaw_rad), std::sin(g.yaw_rad)), v(-u.y(), u.x());
        return 0.5 * g.extent.x() * std::abs(axis.dot(u)) + 0.5 * g.extent.y() * std::abs(axis.dot(v));
      };
      if (std::abs(d.dot(axis)) >= half(a) + half(b) - tol) return false;
    }
  }
  return true;
}

// The floor as a grid over the room's bounding box.
struct FloorGrid {
  Eigen::Vector2d origin;
  double cell;
  int nx, ny;
  std::vector<char> free;  // the chassis fits here (inside the room, clear of walls and objects)
  int index(int x, int y) const { return y * nx + x; }
  Eigen::Vector2d centre(int x, int y) const { return origin + cell * Eigen::Vector2d(x + 0.5, y + 0.5); }
  bool cell_of(const Eigen::Vector2d& p, int* x, int* y) const {
    *x = static_cast<int>(std::floor((p.x() - origin.x()) / cell));
    *y = static_cast<int>(std::floor((p.y() - origin.y()) / cell));
    return *x >= 0 && *y >= 0 && *x < nx && *y < ny;
  }
};

double distance_to_object(const SceneObject& o, const Eigen::Vector2d& p) {
  return o.truth.signed_distance(Eigen::Vector3d(p.x(), p.y(), o.truth.center.z()));
}

FloorGrid floor_grid(const Scene& scene, double radius, double cell) {
  FloorGrid g;
  g.origin = scene.room_min;
  g.cell = cell;
  g.nx = std::max(1, static_cast<int>(std::ceil((scene.room_max.x() - scene.room_min.x()) / cell)));
  g.ny = std::max(1, static_cast<int>(std::ceil((scene.room_max.y() - scene.room_min.y()) / cell)));
  g.free.assign(static_cast<std::size_t>(g.nx) * g.ny, 0);
  for (int y = 0; y < g.ny; ++y)
    for (int x = 0; x < g.nx; ++x) {
      const Eigen::Vector2d c = g.centre(x, y);
      bool ok = scene.in_room(c) && scene.distance_to_walls(c) >= radius;
      for (const SceneObject& o : scene.objects) ok = ok && distance_to_object(o, c) >= radius;
      g.free[g.index(x, y)] = ok;
    }
  return g;
}

// Cells reachable from the start cell through free cells (8-connected).
std::vector<char> reachable(const FloorGrid& g, int sx, int sy) {
  std::vector<char> seen(g.free.size(), 0);
  std::queue<std::pair<int, int>> todo;
  seen[g.index(sx, sy)] = 1;
  todo.push({sx, sy});
  while (!todo.empty()) {
    const auto [x, y] = todo.front();
    todo.pop();
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int u = x + dx, v = y + dy;
        if (u < 0 || v < 0 || u >= g.nx || v >= g.ny) continue;
        const int k = g.index(u, v);
        if (seen[k] || !g.free[k]) continue;
        seen[k] = 1;
        todo.push({u, v});
      }
  }
  return seen;
}

// A straight sight line from p to the object's nearest face: inside the room, through no other
// object's footprint that reaches as high as the object (the camera looks over lower ones: a vase
// on a table).
bool in_sight(const Scene& scene, const Eigen::Vector2d& p, std::size_t target, double step) {
  const SceneObject& o = scene.objects[target];
  auto top = [](const SceneObject& s) { return s.truth.center.z() + 0.5 * s.truth.extent.z(); };
  const Eigen::Vector2d q = o.truth.center.head<2>();
  const double len = (q - p).norm();
  for (double s = 0.0; s < len; s += step) {
    const Eigen::Vector2d r = p + (q - p) * (s / len);
    if (distance_to_object(o, r) <= 0.0) return true;  // reached the target's face
    if (!scene.in_room(r)) return false;
    for (std::size_t k = 0; k < scene.objects.size(); ++k)
      if (k != target && top(scene.objects[k]) >= top(o) && distance_to_object(scene.objects[k], r) < 0.0) return false;
  }
  return true;
}

}  // namespace

Status check_scene(const Scene& scene, const SceneCheckConfig& cfg) {
  const auto& objs = scene.objects;
  for (std::size_t i = 0; i < objs.size(); ++i)
    for (std::size_t j = i + 1; j < objs.size(); ++j)
      if (boxes_overlap(objs[i].truth, objs[j].truth, cfg.overlap_tolerance_m))
        return Status::invalid_argument("scene '" + scene.name + "': objects '" + objs[i].id + "' and '" + objs[j].id +
                                        "' overlap");
  const double radius = scene.robot.chassis.footprint_radius_m + cfg.clearance_m;
  const FloorGrid g = floor_grid(scene, radius, cfg.grid_m);
  int sx = 0, sy = 0;
  if (!g.cell_of(scene.start.head<2>(), &sx, &sy) || !g.free[g.index(sx, sy)])
    return Status::invalid_argument("scene '" + scene.name + "': the start pose leaves the chassis less than " +
                                    format_double(cfg.clearance_m) + " m from a wall or an object");
  const std::vector<char> seen = reachable(g, sx, sy);
  for (std::size_t k = 0; k < objs.size(); ++k) {
    bool near = false, visible = false;
    for (int y = 0; y < g.ny && !(near && visible); ++y)
      for (int x = 0; x < g.nx && !(near && visible); ++x) {
        if (!seen[g.index(x, y)]) continue;
        const Eigen::Vector2d c = g.centre(x, y);
        const double d = distance_to_object(objs[k], c);
        near = near || d <= cfg.max_reach_distance_m;
        if (!visible && d <= cfg.max_view_distance_m) visible = in_sight(scene, c, k, 0.5 * cfg.grid_m);
      }
    if (!near)
      return Status::invalid_argument("scene '" + scene.name + "': object '" + objs[k].id + "' (cluster '" +
                                      objs[k].cluster + "') is not reachable: no pose within " +
                                      format_double(cfg.max_reach_distance_m) + " m of it connects to the start");
    if (!visible)
      return Status::invalid_argument("scene '" + scene.name + "': object '" + objs[k].id +
                                      "' is not visible from any reachable pose");
  }
  return Status::ok();
}

}  // namespace opo
