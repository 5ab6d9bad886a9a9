// Dense Euclidean distance field of occupied space (exact EDT on a voxel grid), queried with
// trilinear interpolation. Built from occupied voxel centres, e.g. an OctoMap's leaves.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "opo/core/status.h"

namespace opo {

class DistanceField {
 public:
  DistanceField() = default;
  // Grid covering [min, max] at `resolution_m`; cells containing an occupied point are 0.
  // Distances are to the nearest occupied cell centre minus half a cell, clamped at 0.
  DistanceField(const std::vector<Eigen::Vector3d>& occupied, const Eigen::Vector3d& min_corner,
                const Eigen::Vector3d& max_corner, double resolution_m);

  bool empty() const { return occupied_count_ == 0; }
  std::size_t occupied_count() const { return occupied_count_; }
  double resolution() const { return resolution_; }
  // Interpolated distance (m) and gradient; outside the grid the distance is +large.
  double distance(const Eigen::Vector3d& p, Eigen::Vector3d* gradient = nullptr) const;
  // Distance of the cell containing p without interpolation (for evaluation).
  double cell_distance(const Eigen::Vector3d& p) const;

 private:
  double at(int x, int y, int z) const;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  double resolution_ = 0.05;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<float> dist_;
  std::size_t occupied_count_ = 0;
};

// Occupied leaf centres of an OctoMap .bt/.ot file, dropping those below floor_z_m.
Result<std::vector<Eigen::Vector3d>> load_octomap_occupied(const std::string& path,
                                                           double floor_z_m, double* resolution_m);

}  // namespace opo
