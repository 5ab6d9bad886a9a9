#include "opo/mapping/occupancy_map.h"

#include "opo/core/io.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <array>
#include <unordered_map>

namespace opo {

namespace {

// A bit per OctoMap key inside a box of keys, with the keys set in the order they were first set.
class KeyBoxSet {
 public:
  void reset(const octomap::OcTreeKey& lo, const octomap::OcTreeKey& hi) {
    lo_ = lo;
    nx_ = static_cast<std::size_t>(hi[0] - lo[0]) + 1;
    ny_ = static_cast<std::size_t>(hi[1] - lo[1]) + 1;
    const std::size_t nz = static_cast<std::size_t>(hi[2] - lo[2]) + 1;
    hi_ = hi;
    bits_.assign((nx_ * ny_ * nz + 63) / 64, 0);
    keys_.clear();
    overflowed_ = false;
  }
  bool inside(const octomap::OcTreeKey& k) const {
    return k[0] >= lo_[0] && k[1] >= lo_[1] && k[2] >= lo_[2] && k[0] <= hi_[0] && k[1] <= hi_[1] && k[2] <= hi_[2];
  }
  bool overflowed() const { return overflowed_; }
  // True when the key was not in the set yet; a key outside the box is not inserted and sets
  // overflowed().
  bool insert(const octomap::OcTreeKey& k) {
    if (!inside(k)) {
      overflowed_ = true;
      return false;
    }
    const std::size_t i = index(k);
    std::uint64_t& word = bits_[i >> 6];
    const std::uint64_t bit = std::uint64_t{1} << (i & 63);
    if (word & bit) return false;
    word |= bit;
    keys_.push_back(k);
    return true;
  }
  bool contains(const octomap::OcTreeKey& k) const {
    if (!inside(k)) return false;
    const std::size_t i = index(k);
    return (bits_[i >> 6] >> (i & 63)) & 1;
  }
  const std::vector<octomap::OcTreeKey>& keys() const { return keys_; }

 private:
  std::size_t index(const octomap::OcTreeKey& k) const {
    return (static_cast<std::size_t>(k[2] - lo_[2]) * ny_ + static_cast<std::size_t>(k[1] - lo_[1])) * nx_ +
           static_cast<std::size_t>(k[0] - lo_[0]);
  }
  octomap::OcTreeKey lo_, hi_;
  std::size_t nx_ = 0, ny_ = 0;
  bool overflowed_ = false;
  std::vector<std::uint64_t> bits_;
  std::vector<octomap::OcTreeKey> keys_;
};

// Boxes of keys larger than this use OctoMap's own insertion (hash sets): 2^27 bits = 16 MiB.
constexpr std::size_t kMaxKeyBoxCells = std::size_t{1} << 27;

}  // namespace

struct OccupancyMap::Impl {
  OccupancyMapConfig config;
  octomap::OcTree tree;
  bool dirty = false;  // inner nodes not yet updated after lazy insertions
  KeyBoxSet endpoints, free_cells, occupied_cells;
  octomap::KeyRay ray;
  // The colours of the points that ended in each voxel, summed (r, g, b, count).
  std::unordered_map<std::uint64_t, std::array<std::uint32_t, 4>> colours;
  static std::uint64_t hash(const octomap::OcTreeKey& k) {
    return (std::uint64_t(k[0]) << 32) | (std::uint64_t(k[1]) << 16) | std::uint64_t(k[2]);
  }
  std::uint32_t colour(const octomap::OcTreeKey& k) const {
    const auto it = colours.find(hash(k));
    if (it == colours.end() || it->second[3] == 0) return kNoColour;
    const auto& c = it->second;
    const std::uint32_t n = c[3];
    return ((c[0] + n / 2) / n << 16) | ((c[1] + n / 2) / n << 8) | ((c[2] + n / 2) / n);
  }
  explicit Impl(const OccupancyMapConfig& c) : config(c), tree(c.resolution_m) {}

  // OctoMap's discretized insertion (OccupancyOcTreeBase::insertPointCloud with discretize =
  // true: computeDiscreteUpdate, computeUpdate, then updateNode on every free and every occupied
  // key) with its key sets as bit sets over the scan's box of keys instead of hash sets, which
  // cost most of the time for long rays (the simulator's 5 m room: ~1.9 M ray keys per frame).
  // The same keys get the same single update; the leaves do not depend on the order of the
  // updates of distinct keys, so the tree is identical (test_mapping_occupancy_map compares it
  // with the stock insertion). False (nothing done) when the box is too large.
  bool insert_discretized(const octomap::Pointcloud& scan, const octomap::point3d& origin, double maxrange, bool lazy) {
    if (scan.size() == 0) return true;
    octomap::OcTreeKey lo = tree.coordToKey(origin), hi = lo;
    std::vector<octomap::OcTreeKey> keys(scan.size());
    for (std::size_t i = 0; i < scan.size(); ++i) {
      keys[i] = tree.coordToKey(scan[i]);
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], keys[i][a]);
        hi[a] = std::max(hi[a], keys[i][a]);
      }
    }
    // Every ray's keys lie between its origin's and its end's (a truncated ray ends nearer); one
    // key of margin for rounding at voxel borders, and a key outside the box after all makes the
    // caller fall back before any node is updated.
    std::size_t cells = 1;
    for (int a = 0; a < 3; ++a) {
      if (lo[a] > 0) --lo[a];
      if (hi[a] < 0xFFFF) ++hi[a];
      cells *= static_cast<std::size_t>(hi[a] - lo[a]) + 1;
    }
    if (cells > kMaxKeyBoxCells) return false;
    endpoints.reset(lo, hi);
    free_cells.reset(lo, hi);
    occupied_cells.reset(lo, hi);
    for (const auto& k : keys) endpoints.insert(k);  // computeDiscreteUpdate: one ray per endpoint voxel
    for (const auto& k : endpoints.keys()) {
      const octomap::point3d p = tree.keyToCoord(k);
      if (maxrange < 0.0 || (p - origin).norm() <= maxrange) {
        if (tree.computeRayKeys(origin, p, ray))
          for (const auto& rk : ray) free_cells.insert(rk);
        octomap::OcTreeKey key;
        if (tree.coordToKeyChecked(p, key)) occupied_cells.insert(key);
      } else {
        const octomap::point3d direction = (p - origin).normalized();
        const octomap::point3d new_end = origin + direction * static_cast<float>(maxrange);
        if (tree.computeRayKeys(origin, new_end, ray))
          for (const auto& rk : ray) free_cells.insert(rk);
      }
    }
    if (free_cells.overflowed() || occupied_cells.overflowed()) return false;
    for (const auto& k : free_cells.keys())  // occupied wins over free
      if (!occupied_cells.contains(k)) tree.updateNode(k, false, lazy);
    for (const auto& k : occupied_cells.keys()) tree.updateNode(k, true, lazy);
    return true;
  }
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
    if (impl_->config.fuse_colour && !cloud.rgba.empty() && (w - t).norm() <= impl_->config.max_range_m) {
      auto& c = impl_->colours[Impl::hash(impl_->tree.coordToKey(octomap::point3d(w.x(), w.y(), w.z())))];
      const std::uint32_t rgb = cloud.rgba[i];
      c[0] += (rgb >> 16) & 0xFF;
      c[1] += (rgb >> 8) & 0xFF;
      c[2] += rgb & 0xFF;
      ++c[3];
    }
  }
  const octomap::point3d origin(t.x(), t.y(), t.z());
  // Lazy evaluation: inner nodes are updated once, before the next query or write.
  if (!impl_->config.discretize || !impl_->insert_discretized(pc, origin, impl_->config.max_range_m, /*lazy=*/true))
    impl_->tree.insertPointCloud(pc, origin, impl_->config.max_range_m, /*lazy_eval=*/true, impl_->config.discretize);
  impl_->dirty = true;
}

void OccupancyMap::mark_occupied(const std::vector<Eigen::Vector3d>& points_world) {
  octomap::OcTree& tree = impl_->tree;
  for (const Eigen::Vector3d& p : points_world)
    if (p.allFinite())
      tree.setNodeValue(octomap::point3d(p.x(), p.y(), p.z()), tree.getClampingThresMaxLog(), /*lazy_eval=*/true);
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

std::vector<std::uint32_t> OccupancyMap::occupied_colours() const {
  octomap::OcTree& tree = impl_->updated();
  std::vector<std::uint32_t> out;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it)
    if (tree.isNodeOccupied(*it)) out.push_back(impl_->colour(it.getKey()));
  return out;
}

std::uint32_t OccupancyMap::colour_at(const Eigen::Vector3d& p) const {
  return impl_->colour(impl_->tree.coordToKey(octomap::point3d(p.x(), p.y(), p.z())));
}

int OccupancyMap::query(const Eigen::Vector3d& p) const {
  octomap::OcTree& tree = impl_->updated();
  const octomap::OcTreeNode* n = tree.search(p.x(), p.y(), p.z());
  if (!n) return -1;
  return tree.isNodeOccupied(n) ? 1 : 0;
}

void OccupancyMap::track_changes() const {
  impl_->tree.enableChangeDetection(true);
  impl_->tree.resetChangeDetection();
}

std::vector<Eigen::Vector3d> OccupancyMap::take_newly_occupied() const {
  octomap::OcTree& tree = impl_->updated();
  std::vector<Eigen::Vector3d> out;
  for (auto it = tree.changedKeysBegin(), end = tree.changedKeysEnd(); it != end; ++it) {
    const octomap::OcTreeNode* n = tree.search(it->first);
    if (n && tree.isNodeOccupied(n)) {
      const octomap::point3d p = tree.keyToCoord(it->first);
      out.emplace_back(p.x(), p.y(), p.z());
    }
  }
  tree.resetChangeDetection();
  return out;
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
