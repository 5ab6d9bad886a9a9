// Triangle meshes for the simulator (assimp stays in mesh.cpp).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "opo/core/box.h"
#include "opo/core/status.h"

namespace opo {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;

  // Axis-aligned bounds (min, max).
  std::pair<Eigen::Vector3f, Eigen::Vector3f> bounds() const;
  TriangleMesh transformed(const Eigen::Isometry3d& T, double scale = 1.0) const;
  void append(const TriangleMesh& other);
  static TriangleMesh box(const Eigen::Vector3f& min_corner, const Eigen::Vector3f& max_corner);
};

// Loads every mesh of a model file (Collada, OBJ, ...) in metres with +z up: Collada's unit is
// applied and its up axis is honoured (Z_UP files are not rotated to y-up).
Result<TriangleMesh> load_mesh(const std::string& path);

// Gravity-aligned box of a mesh placed with yaw: in the object frame (yaw 0) the mesh's
// bounds, then rotated — the ground truth an estimated object box is compared with.
GravityBox mesh_box(const TriangleMesh& mesh_in_object_frame, const Eigen::Vector3d& xyz, double yaw_rad);

// The object-frame box is not always the tightest gravity-aligned box of a mesh: a vase with
// flowers has a footprint whose bounding rectangle is as small at yaw 0 as at about 50 degrees
// (0.01087 vs 0.01085 m^2). An estimator that fits the tightest box cannot tell such yaws apart,
// so they are all true orientations. Returns the yaws (world frame, the mesh placed with yaw_rad)
// of the local minima of the footprint's bounding-rectangle area (period 90 degrees) whose area
// is at most (1 + area_tolerance) times the object-frame box's, each within 45 degrees of
// yaw_rad (a quarter turn is the same box): for a rectangular mesh just its own yaw, for the
// vase about +2 and -40 degrees, for the SUV +-1.2 degrees (its sides are not quite flat).
std::vector<double> mesh_equivalent_yaws(const TriangleMesh& mesh_in_object_frame, double yaw_rad,
                                         double area_tolerance = 0.01);

}  // namespace opo
