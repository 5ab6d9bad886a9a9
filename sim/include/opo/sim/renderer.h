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
  // |cos| of the angle between the viewing ray and the surface normal (1 = facing the camera,
  // 0 = grazing), for shading and the sensor model's grazing-angle dropout.
  std::vector<float> cos_incidence;
  // Diffuse shading |cos| between the surface normal and a fixed world light direction (from
  // above, slightly sideways): independent of the viewpoint, like a matte surface under room
  // light, so a surface point keeps its grey value across frames (photometric tracking).
  std::vector<float> shade;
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
  // Same, with moving geometry (the robot's body at this instant) rendered over the static scene
  // under `dynamic_id`; the dynamic mesh is built into a throw-away Embree scene per call.
  RenderOutput render(const PinholeCamera& camera, const Eigen::Isometry3d& T_world_camera,
                      const TriangleMesh& dynamic_mesh, std::uint16_t dynamic_id) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace opo
