// Per-object truncated signed distance field fused from the masked depth of every frame that
// sees the object (stands in for the paper's DeepSDF model), and the fit of a gravity-aligned
// box and an ellipsoid to its zero level set. Free space — voxels that rays passed through —
// is remembered, so sides never observed cannot make the fit grow without bound.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "opo/core/box.h"
#include "opo/core/camera.h"
#include "opo/perception/rgbd.h"

namespace opo {

class ObjectSdf {
 public:
  // A grid over the box inflated by margin_m on every side.
  ObjectSdf(const GravityBox& initial_box, double voxel_m = 0.02, double truncation_m = 0.06,
            double margin_m = 0.4);

  // Extends the grid (every fused value kept, same voxel lattice) so that it covers `box`
  // inflated by margin_m: objects first seen in part grow as more of them comes into view.
  void cover(const GravityBox& box, double margin_m);
  // mask: width*height, non-zero where the pixel belongs to this object.
  void integrate(const DepthImage& depth, const std::vector<std::uint8_t>& mask, const PinholeCamera& camera,
                 const Eigen::Isometry3d& T_world_camera);

  // Voxel centres on the zero level set (|sdf| < half a voxel, seen at least twice).
  std::vector<Eigen::Vector3f> surface_points() const;
  // True when rays have passed through the voxel containing p more often than they ended there.
  bool observed_free(const Eigen::Vector3d& p) const;
  // Signed distance at p (truncated; +truncation where unobserved).
  double sdf(const Eigen::Vector3d& p) const;

  // Box from the zero level set (yaw minimising the footprint, robust extents); ellipsoid from a
  // linear least-squares quadric fit to the same points in the box frame, shrunk until at most
  // 10 % of its interior lies in observed free space.
  void fit(GravityBox* box, Ellipsoid* ellipsoid, double percentile = 0.02) const;

 private:
  int index(int x, int y, int z) const { return (z * ny_ + y) * nx_ + x; }
  bool cell_of(const Eigen::Vector3d& p, int* x, int* y, int* z) const;
  Eigen::Vector3d origin_;
  double voxel_, trunc_;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<float> sdf_, weight_;
  std::vector<std::uint16_t> free_hits_, surface_hits_;
};

}  // namespace opo
