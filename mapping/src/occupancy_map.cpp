#include "opo/mapping/occupancy_map.h"

#include "opo/core/io.h"

#include <octomap/OcTree.h>

#include <cstdio>
#include <filesystem>

namespace opo {

struct OccupancyMap::Impl {
  OccupancyMapConfig config;
  octomap::OcTree tree;
  bool dirty = false;  // inner nodes not yet updated after lazy insertions
  explicit Impl(const OccupancyMapConfig& c) : config(c), tree(c.resolution_m) {}
  octomap::OcTree& updated() {
    if (dirty) {
      tree.updateInnerOccupancy();
      dirty = false;
    }
    return tree;
  }
};

OccupancyMap::OccupancyMap(const OccupancyMapConfig& config) : impl_(std::make_unique<Impl>(config)) {}
OccupancyMap::~OccupancyMap() = default;

void OccupancyMap::insert(const PointCloud& cloud, const Eigen::Isometry3d& T_wc) {
  octomap::Pointcloud pc;
  pc.reserve(cloud.size());
  const Eigen::Matrix3f R = T_wc.linear().cast<float>();
  const Eigen::Vector3f t = T_wc.translation().cast<float>();
  const int stride = std::max(1, impl_->config.pixel_stride);
  const int W = std::max(1, cloud.width);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (stride > 1 && cloud.organized() && (((i % W) % stride) || ((i / W) % stride))) continue;
    const Eigen::Vector3f& p = cloud.points[i];
    if (!p.allFinite()) continue;
    const Eigen::Vector3f w = R * p + t;
    pc.push_back(w.x(), w.y(), w.z());
  }
  const octomap::point3d origin(t.x(), t.y(), t.z());
  // Lazy evaluation: inner nodes are updated once, before the next query or write.
  impl_->tree.insertPointCloud(pc, origin, impl_->config.max_range_m, /*lazy_eval=*/true, impl_->config.discretize);
  impl_->dirty = true;
}

std::size_t OccupancyMap::num_leaves() const { return impl_->updated().getNumLeafNodes(); }

std::size_t OccupancyMap::num_occupied() const {
  octomap::OcTree& tree = impl_->updated();
  std::size_t n = 0;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) n += tree.isNodeOccupied(*it);
  return n;
}

std::vector<Eigen::Vector3d> OccupancyMap::occupied_centers() const {
  octomap::OcTree& tree = impl_->updated();
  std::vector<Eigen::Vector3d> out;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it)
    if (tree.isNodeOccupied(*it)) out.emplace_back(it.getX(), it.getY(), it.getZ());
  return out;
}

int OccupancyMap::query(const Eigen::Vector3d& p) const {
  octomap::OcTree& tree = impl_->updated();
  const octomap::OcTreeNode* n = tree.search(p.x(), p.y(), p.z());
  if (!n) return -1;
  return tree.isNodeOccupied(n) ? 1 : 0;
}

Status OccupancyMap::write(const std::string& path) const {
  const bool full = path.size() > 3 && path.substr(path.size() - 3) == ".ot";
  const std::string tmp = path + ".tmp" + (full ? ".ot" : ".bt");
  octomap::OcTree& tree = impl_->updated();
  const bool ok = full ? tree.write(tmp) : tree.writeBinaryConst(tmp);
  if (!ok) {
    std::remove(tmp.c_str());
    return Status::io_error("cannot write the OctoMap '" + path + "'");
  }
  return commit_temp_file(tmp, path);
}

}  // namespace opo
