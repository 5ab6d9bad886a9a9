// Embree ray-casting renderer: depth (axial, metres) and instance labels at pinhole intrinsics.
// Embree types stay inside renderer.cpp.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <vector>

#include "opo/core/camera.h"
#include "opo/sim/mesh.h"

namespace opo {

struct RenderOutput {
  int width = 0, height = 0;
  std::vector<float> depth_m;          // 0 = no hit
  std::vector<std::uint16_t> labels;   // instance id given at add_mesh, 0 = none
};

class Renderer {
 public:
  Renderer();
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Static geometry (world frame) with an instance id (0 for walls/floor).
  void add_mesh(const TriangleMesh& mesh_world, std::uint16_t id);
  // Must be called after adding meshes and before rendering.
  void commit();
  RenderOutput render(const PinholeCamera& camera, const Eigen::Isometry3d& T_world_camera) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace opo
