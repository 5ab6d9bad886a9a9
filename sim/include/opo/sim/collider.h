// The simulator's physics geometry: the scene's objects as the meshes the renderer draws, for
// the distance from a point to the nearest object surface (Embree's closest-point query).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>

#include "opo/sim/scene.h"

namespace opo {

class MeshCollider {
 public:
  // Triangles lying on the floor (all three vertices below kFloorLevelM) are left out: the
  // floor is the floor's business, and a chassis sphere resting on it would always touch them.
  static constexpr double kFloorLevelM = 0.02;

  explicit MeshCollider(const Scene& scene);
  ~MeshCollider();
  MeshCollider(const MeshCollider&) = delete;
  MeshCollider& operator=(const MeshCollider&) = delete;

  struct Nearest {
    double distance_m = 0.0;
    int object = -1;  // index into Scene::objects
  };
  // The nearest object surface within max_distance_m of p; nullopt when there is none.
  std::optional<Nearest> nearest(const Eigen::Vector3d& p, double max_distance_m) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Closest point to p on the triangle (a, b, c) (Ericson, Real-Time Collision Detection, 5.1.5).
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                          const Eigen::Vector3d& c);

}  // namespace opo
