// Point clouds in opo's own types (PCL stays inside perception/src): organised (width x height,
// row-major, NaN = invalid) or unorganised (height 1).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "opo/core/status.h"

namespace opo {

struct PointCloud {
  int width = 0;
  int height = 1;
  std::vector<Eigen::Vector3f> points;  // metres, sensor or world frame; NaN = invalid
  std::vector<std::uint32_t> rgba;      // optional (empty or one per point)

  bool organized() const { return height > 1; }
  std::size_t size() const { return points.size(); }
  bool valid(std::size_t i) const { return points[i].allFinite(); }
};

// Reads x, y, z (and rgba/rgb when present) from a PCD file; labels too when `labels` is given
// and the file has a "label" field (empty otherwise).
Result<PointCloud> load_pcd(const std::string& path, std::vector<std::uint32_t>* labels = nullptr);

// Writes the input file's points and fields unchanged, in the same order, plus (or replacing) a
// uint32 "label" field; binary PCD, atomically (temp file + rename).
Status write_pcd_with_labels(const std::string& input_path, const std::vector<std::uint32_t>& labels,
                             const std::string& output_path);

}  // namespace opo

namespace opo {
// Hash key of an integer voxel cell (21 bits per axis), shared by voxel grids and hashes.
inline long long voxel_cell_key(int x, int y, int z) {
  return (static_cast<long long>(x & 0x1FFFFF) << 42) | (static_cast<long long>(y & 0x1FFFFF) << 21) |
         static_cast<long long>(z & 0x1FFFFF);
}

// Voxel-grid downsampling: the first point of every occupied voxel (deterministic, keeps input
// order). Invalid points are dropped.
std::vector<Eigen::Vector3f> voxel_downsample(const std::vector<Eigen::Vector3f>& points, double voxel_m);

// Plain xyz clouds, with colour (0xRRGGBB per point: PCL's rgb field, PLY's red/green/blue
// uchar properties) when given: binary PCD, and standard binary PLY (no PCL camera element, so
// MeshLab / Open3D / CloudCompare read it). Both atomic.
Status write_points_pcd(const std::vector<Eigen::Vector3f>& points, const std::string& path,
                        const std::vector<std::uint32_t>* rgb = nullptr);
Status write_points_ply(const std::vector<Eigen::Vector3f>& points, const std::string& path,
                        const std::vector<std::uint32_t>* rgb = nullptr);
// A triangle mesh as binary little-endian PLY: vertices x, y, z (float) and one int property
// `value_name` each; faces as vertex_indices lists. Atomic.
Status write_mesh_ply(const std::vector<Eigen::Vector3f>& vertices, const std::vector<std::int32_t>& vertex_values,
                      const std::string& value_name, const std::vector<std::array<std::int32_t, 3>>& triangles,
                      const std::string& path);
}  // namespace opo
