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
#include "opo/perception/normal_yaw.h"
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
  // depth_noise_per_m: the sensor's axial noise model sigma(z) = depth_noise_per_m * z^2 (Kinect
  // v1: about 1.4e-3). Each measurement then weighs s0^2 / (s0^2 + sigma^2), s0 = voxel / sqrt(12)
  // (a voxel's own quantisation): inverse-variance fusion, so a far, noisy view cannot wash out
  // what near views measured; and a ray counts as passing through a voxel only when it ends more
  // than max(truncation, 3 sigma) behind it (noise is not free space). 0: every measurement
  // weighs 1 and the truncation alone decides.
  void integrate(const DepthImage& depth, const std::vector<std::uint8_t>& mask, const PinholeCamera& camera,
                 const Eigen::Isometry3d& T_world_camera, double depth_noise_per_m = 0.0);

  // Voxel centres on the zero level set (|sdf| < half a voxel, measured at least twice).
  std::vector<Eigen::Vector3f> surface_points() const;
  // Unit normals of every stride-th surface voxel (in surface_points' order): the plane through
  // the zero crossings of the surface voxels within 2 voxels (each voxel centre moved along the
  // field's gradient onto the zero level set). Not the gradient itself: the field is a projective
  // (axial) distance whose slope differs between views, so where views' truncation differs from
  // voxel to voxel the gradient tilts by degrees, while the zero crossings agree. Zero where
  // fewer than 8 neighbours or no plane (edges, corners, thin parts).
  std::vector<Eigen::Vector3f> surface_normals(int stride = 1) const;
  // True when rays have passed through the voxel containing p more often than they ended there.
  bool observed_free(const Eigen::Vector3d& p) const;
  // Signed distance at p (truncated; +truncation where unobserved).
  double sdf(const Eigen::Vector3d& p) const;
  double voxel_m() const { return voxel_; }

  // Box from the zero level set, robust extents, with the yaw of the object's vertical faces
  // (dominant_normal_yaw of the surface normals) when at least `min_normal_support` of the
  // horizontal normals agree on it, else the yaw minimising the footprint; ellipsoid from a
  // linear least-squares quadric fit to the same points in the box frame, shrunk until at most
  // 10 % of its interior lies in observed free space.
  // Returns the faces' yaw estimate; the box took its yaw when `*yaw_from_faces`.
  NormalYaw fit(GravityBox* box, Ellipsoid* ellipsoid, double percentile = 0.02, double min_normal_support = 0.3,
                bool* yaw_from_faces = nullptr) const;

 private:
  int index(int x, int y, int z) const { return (z * ny_ + y) * nx_ + x; }
  bool is_surface(int i) const;
  std::vector<Eigen::Vector3i> surface_voxels() const;  // grid coordinates, in grid order
  Eigen::Vector3f centre_of(const Eigen::Vector3i& voxel) const;
  std::vector<Eigen::Vector3f> centres_of(const std::vector<Eigen::Vector3i>& voxels) const;
  std::vector<Eigen::Vector3f> normals_of(const std::vector<Eigen::Vector3i>& voxels, int stride) const;
  // Field gradient (per metre) by central differences over observed voxels; false where an axis
  // has no observed neighbour.
  bool gradient(int x, int y, int z, Eigen::Vector3d* g) const;
  bool cell_of(const Eigen::Vector3d& p, int* x, int* y, int* z) const;
  Eigen::Vector3d origin_;
  double voxel_, trunc_;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<float> sdf_, weight_;
  std::vector<std::uint16_t> free_hits_, surface_hits_, measured_;  // measured_: fused measurements
};

}  // namespace opo
