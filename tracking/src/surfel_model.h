// Internal to tracking/: the surfel model the frames are registered against - surfels in a
// voxel hash, grouped in blocks so that rendering visits only the blocks in view - and its
// rendering at a pose.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "frame_points.h"
#include "opo/tracking/tracker.h"

namespace opo::tracking {

struct Surfel {
  Eigen::Vector3f p = Eigen::Vector3f::Zero();
  Eigen::Vector3f n = Eigen::Vector3f::Zero();
  float w = 0.0f;
  float intensity = -1.0f;  // grey 0..1, -1 when the frames had no colour
};

inline std::uint64_t voxel_key(const Eigen::Vector3f& p, float inv_voxel) {
  const auto q = [&](float x) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(x * inv_voxel)) + (1 << 20)) & 0x1FFFFF; };
  return q(p.x()) | (q(p.y()) << 21) | (q(p.z()) << 42);
}


// The model rendered at a pose: per pixel (reduced resolution, with a margin) the nearest surfel.
struct Reference {
  int W = 0, H = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::vector<int> idx;            // surfel index per pixel, -1 none
  std::vector<Eigen::Vector3f> p, n;  // world
  std::vector<float> intensity;
};

class SurfelModel {
 public:
  explicit SurfelModel(const TrackerConfig& cfg) : cfg_(cfg) {}
  std::size_t size() const { return model_.size(); }
  // Fuses a tracked frame's points at T.
  void fuse(const std::vector<SourcePoint>& pts, const Eigen::Isometry3d& T);
  Reference render(const PinholeCamera& K, const Eigen::Isometry3d& T) const;
  // Share of the frame's points (level mask) that lie clearly in front of the model's surfaces
  // rendered at T_ref, with the frame at T: where the map has seen free space.
  double free_space_violation(const std::vector<SourcePoint>& src, const Reference& ref, const Eigen::Isometry3d& T_ref,
                              const Eigen::Isometry3d& T, int mask) const;

 private:
  bool near_frozen_surface(const Eigen::Vector3f& p, const Eigen::Vector3f& n, const Eigen::Vector3f& ray, float inv) const;
  void update(Surfel& m, const Eigen::Vector3f& p, const Eigen::Vector3f& n, float intensity) const;

  struct Block {
    Eigen::Vector3f centre;
    std::vector<std::uint32_t> ids;
  };
  static constexpr int kBlockVoxels = 16;
  TrackerConfig cfg_;
  std::unordered_map<std::uint64_t, std::uint32_t> model_;  // voxel key -> surfel index
  std::vector<Surfel> surfels_;
  std::unordered_map<std::uint64_t, Block> blocks_;
};

}  // namespace opo::tracking
