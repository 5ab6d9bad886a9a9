// OctoMap fusion of RGB-D frames (OctoMap stays inside occupancy_map.cpp).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "opo/core/config.h"
#include "opo/core/status.h"
#include "opo/perception/cloud.h"

namespace opo {

struct OccupancyMapConfig {
  double resolution_m = 0.05;
  double max_range_m = 5.0;       // rays are truncated here (free space up to it, no endpoint)
  bool discretize = true;         // OctoMap's discretized insertion: one ray per voxel endpoint
  int pixel_stride = 2;           // use every n-th pixel (and row) of organised clouds
  bool fuse_colour = true;        // keep each voxel's mean colour (the coloured exports)
  Status validate() const;
};
void read_config(const yaml::Reader& r, OccupancyMapConfig* c);
void write_config(ConfigWriter& w, const OccupancyMapConfig& c);

class OccupancyMap {
 public:
  explicit OccupancyMap(const OccupancyMapConfig& config = OccupancyMapConfig());
  ~OccupancyMap();
  OccupancyMap(const OccupancyMap&) = delete;
  OccupancyMap& operator=(const OccupancyMap&) = delete;

  // Inserts a cloud given in the camera frame, with its sensor origin at T_world_camera.
  void insert(const PointCloud& cloud_camera, const Eigen::Isometry3d& T_world_camera);

  // Marks the voxels holding these world points occupied, at the tree's upper clamping bound,
  // without a ray: space the robot found occupied by touching it (a contact), where no depth
  // ray ended. A later ray through such a voxel frees it as it frees any other.
  void mark_occupied(const std::vector<Eigen::Vector3d>& points_world);

  std::size_t num_leaves() const;
  std::size_t num_occupied() const;
  std::vector<Eigen::Vector3d> occupied_centers() const;
  // The fused colour (0xRRGGBB, the mean of the coloured points that ended in the voxel) of each
  // occupied voxel, in occupied_centers()' order; kNoColour where no coloured point ended.
  static constexpr std::uint32_t kNoColour = 0x808080;
  std::vector<std::uint32_t> occupied_colours() const;
  // The fused colour of the voxel holding p (kNoColour when none).
  std::uint32_t colour_at(const Eigen::Vector3d& p) const;
  // 1 occupied, 0 free, -1 unknown.
  int query(const Eigen::Vector3d& p_world) const;

  // Change tracking, for one consumer (the active loop watching a plan): after
  // track_changes(), take_newly_occupied() returns the centres of the voxels that turned
  // occupied since the previous take (or since track_changes) and starts over. It is the
  // observer's state, not the map's, so both are const.
  void track_changes() const;
  std::vector<Eigen::Vector3d> take_newly_occupied() const;

  // Binary .bt (occupancy only) or full .ot; written atomically.
  Status write(const std::string& path) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace opo
