#include "opo/perception/segmentation.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>
#include <unordered_map>

#include "opo/core/io.h"
#include "opo/core/config_fields.h"

namespace opo {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

struct UnionFind {
  std::vector<int> parent, rank;
  explicit UnionFind(std::size_t n) : parent(n), rank(n, 0) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (rank[a] < rank[b]) std::swap(a, b);
    parent[b] = a;
    if (rank[a] == rank[b]) ++rank[a];
  }
};

// Neighbour lists of an unorganised cloud from a voxel hash (cell = radius).
class VoxelNeighbors {
 public:
  VoxelNeighbors(const PointCloud& c, double r) : cloud_(c), r_(r) {
    for (std::size_t i = 0; i < c.size(); ++i)
      if (c.valid(i)) cells_[key(cell_of(c.points[i]))].push_back(static_cast<int>(i));
  }
  template <typename F>
  void for_each(int i, F&& f) const {
    const Eigen::Vector3i c = cell_of(cloud_.points[i]);
    const float r2 = static_cast<float>(r_ * r_);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto it = cells_.find(key(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == cells_.end()) continue;
          for (int j : it->second)
            if (j != i && (cloud_.points[j] - cloud_.points[i]).squaredNorm() < r2) f(j);
        }
  }

 private:
  Eigen::Vector3i cell_of(const Eigen::Vector3f& p) const {
    return (p.cast<double>() / r_).array().floor().cast<int>();
  }
  static long long key(const Eigen::Vector3i& c) {
    return voxel_cell_key(c.x(), c.y(), c.z());
  }
  const PointCloud& cloud_;
  double r_;
  std::unordered_map<long long, std::vector<int>> cells_;
};

Eigen::Vector3f pca_normal(const std::vector<Eigen::Vector3f>& pts, const Eigen::Vector3f& view) {
  if (pts.size() < 5) return Eigen::Vector3f::Constant(kNaN);
  Eigen::Vector3f mean = Eigen::Vector3f::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<float>(pts.size());
  Eigen::Matrix3f C = Eigen::Matrix3f::Zero();
  for (const auto& p : pts) C += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> es;
  es.computeDirect(C);  // closed form for 3x3: ~10x faster than the iterative solver
  Eigen::Vector3f n = es.eigenvectors().col(0);
  if (!n.allFinite()) return Eigen::Vector3f::Constant(kNaN);
  if (n.dot(view) > 0) n = -n;  // face the sensor: n·(p - sensor) < 0
  return n;
}

double max_edge(const SegmentationConfig& c, float depth) {
  return c.max_edge_base_m + c.max_edge_depth_slope * double(depth) * depth;
}

}  // namespace

template <class C, class V>
void visit_segmentation(C& c, V& v) {
  using namespace config;  // the ranges
  v("neighbor_radius_m", c.neighbor_radius_m, positive());
  v("normal_window_px", c.normal_window_px, in(1, 10));
  v("normal_window_stride", c.normal_window_stride, at_least(1));
  v("max_edge_base_m", c.max_edge_base_m, positive());
  v("max_edge_depth_slope", c.max_edge_depth_slope, non_negative());
  v("smooth_angle_deg", c.smooth_angle_deg, in(0, 180));
  v("concavity_tolerance", c.concavity_tolerance, non_negative());
  v("patch_smooth_angle_deg", c.patch_smooth_angle_deg, in(0, 180));
  v("patch_concavity_tolerance", c.patch_concavity_tolerance, non_negative());
  v("min_patch_points", c.min_patch_points, at_least(1));
  v("min_boundary_edges", c.min_boundary_edges, non_negative());
  v("use_color", c.use_color);
  v("color_edge_threshold", c.color_edge_threshold, non_negative());
  v("patch_color_threshold", c.patch_color_threshold, non_negative());
  v("remove_support_plane", c.remove_support_plane);
  v("plane_distance_m", c.plane_distance_m, positive());
  v("plane_normal_angle_deg", c.plane_normal_angle_deg, in(0, 90));
  v("plane_iterations", c.plane_iterations, in(1, 100000));
  v("min_plane_points", c.min_plane_points, at_least(1));
  v("min_segment_points", c.min_segment_points, at_least(1));
  v("seed", c.seed);
  v("max_points", c.max_points, in(1, 50000000));
}

OPO_CONFIG_IO(SegmentationConfig, visit_segmentation)

Result<SegmentationConfig> load_segmentation_config(const std::string& path) {
  SegmentationConfig c;
  if (Status s = config::read_config_file(path, &c); !s) return s;
  return c;
}

std::vector<Eigen::Vector3f> estimate_normals(const PointCloud& cloud, const SegmentationConfig& cfg) {
  std::vector<Eigen::Vector3f> normals(cloud.size(), Eigen::Vector3f::Constant(kNaN));
  std::vector<Eigen::Vector3f> nb;
  if (cloud.organized()) {
    const int W = cloud.width, H = cloud.height, w = cfg.normal_window_px;
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * W + u;
        if (!cloud.valid(i)) continue;
        const Eigen::Vector3f& p = cloud.points[i];
        const double lim = 3.0 * max_edge(cfg, p.z()) * w;
        nb.clear();
        // Every other pixel of the window: the same support for a quarter of the work.
        const int ws = std::max(1, cfg.normal_window_stride);
        for (int dv = -w; dv <= w; dv += ws)
          for (int du = -w; du <= w; du += ws) {
            const int uu = u + du, vv = v + dv;
            if (uu < 0 || vv < 0 || uu >= W || vv >= H) continue;
            const std::size_t j = static_cast<std::size_t>(vv) * W + uu;
            if (cloud.valid(j) && (cloud.points[j] - p).norm() < lim) nb.push_back(cloud.points[j]);
          }
        normals[i] = pca_normal(nb, p);
      }
  } else {
    const VoxelNeighbors grid(cloud, 2.0 * cfg.neighbor_radius_m);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      if (!cloud.valid(i)) continue;
      nb.clear();
      nb.push_back(cloud.points[i]);
      grid.for_each(static_cast<int>(i), [&](int j) { nb.push_back(cloud.points[j]); });
      normals[i] = pca_normal(nb, cloud.points[i]);
    }
  }
  return normals;
}

namespace {
// The three stages on one (organised or unorganised) cloud.
SegmentationResult segment_impl(const PointCloud& cloud, const SegmentationConfig& cfg) {
  const std::vector<Eigen::Vector3f> normals = estimate_normals(cloud, cfg);
  const SupportPlane plane = cfg.remove_support_plane ? fit_support_plane(cloud, normals, cfg) : SupportPlane{};
  return segment_objects(cloud, normals, plane, cfg);
}

// An unorganised cloud seen from one sensor at the origin (a cropped or filtered RGB-D frame)
// can be put back on a pixel grid; the organised path is then used. Returns false when the
// projection is not nearly one point per pixel.
bool reorganize(const PointCloud& in, PointCloud* grid, std::vector<int>* point_of_pixel,
                std::vector<int>* pixel_of_point) {
  constexpr int W = 640, H = 480;
  constexpr double f = 525.0, cx = 319.5, cy = 239.5;
  grid->width = W;
  grid->height = H;
  grid->points.assign(W * H, Eigen::Vector3f::Constant(kNaN));
  grid->rgba.assign(in.rgba.empty() ? 0 : W * H, 0);
  point_of_pixel->assign(W * H, -1);
  pixel_of_point->assign(in.size(), -1);
  std::size_t valid = 0, collisions = 0;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const Eigen::Vector3f& p = in.points[i];
    if (!p.allFinite() || p.z() <= 0.05f) continue;
    ++valid;
    const int u = static_cast<int>(std::lround(f * p.x() / p.z() + cx)), v = static_cast<int>(std::lround(f * p.y() / p.z() + cy));
    if (u < 0 || v < 0 || u >= W || v >= H) return false;
    const int k = v * W + u;
    (*pixel_of_point)[i] = k;
    const int prev = (*point_of_pixel)[k];
    if (prev >= 0) {
      ++collisions;
      if (in.points[prev].z() <= p.z()) continue;  // keep the nearer point
    }
    (*point_of_pixel)[k] = static_cast<int>(i);
    grid->points[k] = p;
    if (!in.rgba.empty()) grid->rgba[k] = in.rgba[i];
  }
  return valid > 0 && collisions < 0.05 * valid;
}
}  // namespace

SegmentationResult segment_cloud(const PointCloud& cloud, const SegmentationConfig& cfg) {
  if (!cloud.organized()) {
    PointCloud grid;
    std::vector<int> point_of_pixel, pixel_of_point;
    if (reorganize(cloud, &grid, &point_of_pixel, &pixel_of_point)) {
      const SegmentationResult g = segment_impl(grid, cfg);
      SegmentationResult out = g;
      out.labels.assign(cloud.size(), 0);
      for (std::size_t i = 0; i < cloud.size(); ++i)
        if (pixel_of_point[i] >= 0) out.labels[i] = g.labels[pixel_of_point[i]];
      return out;
    }
  }
  return segment_impl(cloud, cfg);
}

SupportPlane fit_support_plane(const PointCloud& cloud, const std::vector<Eigen::Vector3f>& normals,
                               const SegmentationConfig& cfg) {
  SupportPlane out;
  const std::size_t n = cloud.size();
  out.inlier.assign(n, 0);
  out.excluded.assign(n, 0);
  std::vector<int> valid;
  for (std::size_t i = 0; i < n; ++i)
    if (cloud.valid(i) && normals[i].allFinite()) valid.push_back(static_cast<int>(i));
  if (static_cast<int>(valid.size()) < cfg.min_plane_points) return out;
  // RANSAC on points with normals: an inlier is near the plane and its normal agrees.
  std::mt19937 rng(cfg.seed);
  std::uniform_int_distribution<std::size_t> pick(0, valid.size() - 1);
  const float cos_n = static_cast<float>(std::cos(cfg.plane_normal_angle_deg * M_PI / 180.0));
  const float cos_g = static_cast<float>(std::cos(cfg.gravity_angle_deg * M_PI / 180.0));
  const std::size_t stride = std::max<std::size_t>(1, valid.size() / 20000);
  Eigen::Vector4f best = Eigen::Vector4f::Zero();
  std::size_t best_count = 0;
  for (int it = 0; it < cfg.plane_iterations; ++it) {
    const Eigen::Vector3f a = cloud.points[valid[pick(rng)]], b = cloud.points[valid[pick(rng)]],
                          c = cloud.points[valid[pick(rng)]];
    Eigen::Vector3f nn = (b - a).cross(c - a);
    if (nn.norm() < 1e-6f) continue;
    nn.normalize();
    if (cfg.gravity_up) {
      const Eigen::Vector3f up = cfg.gravity_up->cast<float>().normalized();
      if (std::abs(nn.dot(up)) < cos_g) continue;
    }
    const float d = -nn.dot(a);
    std::size_t count = 0;
    for (std::size_t k = 0; k < valid.size(); k += stride) {
      const int i = valid[k];
      if (std::abs(nn.dot(cloud.points[i]) + d) < cfg.plane_distance_m && std::abs(nn.dot(normals[i])) > cos_n) ++count;
    }
    if (count > best_count) {
      best_count = count;
      best = Eigen::Vector4f(nn.x(), nn.y(), nn.z(), d);
    }
  }
  if (best_count * stride < static_cast<std::size_t>(cfg.min_plane_points)) return out;
  // Refine by least squares on the inliers, orient towards the sensor (origin) or up.
  std::vector<Eigen::Vector3f> in;
  for (int i : valid)
    if (std::abs(best.head<3>().dot(cloud.points[i]) + best[3]) < cfg.plane_distance_m &&
        std::abs(best.head<3>().dot(normals[i])) > cos_n)
      in.push_back(cloud.points[i]);
  Eigen::Vector3f mean = Eigen::Vector3f::Zero();
  for (const auto& p : in) mean += p;
  mean /= static_cast<float>(in.size());
  Eigen::Matrix3f C = Eigen::Matrix3f::Zero();
  for (const auto& p : in) C += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> es(C);
  Eigen::Vector3f nn = es.eigenvectors().col(0);
  const Eigen::Vector3f toward = cfg.gravity_up ? cfg.gravity_up->cast<float>() : Eigen::Vector3f(-mean);
  if (nn.dot(toward) < 0) nn = -nn;
  const float d = -nn.dot(mean);
  out.found = true;
  out.plane << nn.cast<double>(), d;
  mark_support_plane(cloud, normals, cfg, &out);
  return out;
}

void mark_support_plane(const PointCloud& cloud, const std::vector<Eigen::Vector3f>& normals,
                        const SegmentationConfig& cfg, SupportPlane* plane) {
  plane->inlier.assign(cloud.size(), 0);
  plane->excluded.assign(cloud.size(), 0);
  if (!plane->found) return;
  const Eigen::Vector3f nn = plane->plane.head<3>().cast<float>();
  const float d = static_cast<float>(plane->plane[3]);
  const float cos_n = static_cast<float>(std::cos(cfg.plane_normal_angle_deg * M_PI / 180.0));
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!cloud.valid(i) || !normals[i].allFinite()) continue;
    const float dist = nn.dot(cloud.points[i]) + d;
    if (std::abs(dist) < cfg.plane_distance_m && std::abs(nn.dot(normals[i])) > cos_n) {
      plane->inlier[i] = 1;
      plane->excluded[i] = 1;
    } else if (dist < -cfg.plane_distance_m) {
      plane->excluded[i] = 1;  // beyond the support plane: not an object on it
    }
  }
}

SegmentationResult segment_objects(const PointCloud& cloud, const std::vector<Eigen::Vector3f>& normals,
                                   const SupportPlane& plane, const SegmentationConfig& cfg) {
  SegmentationResult out;
  const std::size_t n = cloud.size();
  out.labels.assign(n, 0);
  std::vector<int> valid;
  for (std::size_t i = 0; i < n; ++i)
    if (cloud.valid(i) && normals[i].allFinite()) valid.push_back(static_cast<int>(i));
  if (valid.empty()) return out;
  std::vector<char> excluded(n, 0);  // plane or below it
  if (plane.found) {
    out.plane_found = true;
    out.plane = plane.plane;
    for (std::size_t i = 0; i < n && i < plane.excluded.size(); ++i) {
      excluded[i] = plane.excluded[i];
      if (plane.inlier[i]) out.labels[i] = 1;
    }
  }

  // ---- stage 1: smooth patches (close, similar normals, not concave)
  const float cos_smooth = static_cast<float>(std::cos(cfg.smooth_angle_deg * M_PI / 180.0));
  std::vector<std::pair<int, int>> edges;  // close neighbour pairs (both usable)
  auto close_pair = [&](int a, int b) {
    if (excluded[a] || excluded[b]) return false;
    if (!normals[b].allFinite() || !cloud.points[b].allFinite()) return false;
    const float len = (cloud.points[a] - cloud.points[b]).norm();
    return len > 0.0f && len <= max_edge(cfg, std::min(cloud.points[a].z(), cloud.points[b].z()));
  };
  if (cloud.organized()) {
    const int W = cloud.width, H = cloud.height;
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        const int i = v * W + u;
        if (excluded[i] || !cloud.valid(i) || !normals[i].allFinite()) continue;
        if (u + 1 < W && close_pair(i, i + 1)) edges.emplace_back(i, i + 1);
        if (v + 1 < H && close_pair(i, i + W)) edges.emplace_back(i, i + W);
        if (u + 1 < W && v + 1 < H && close_pair(i, i + W + 1)) edges.emplace_back(i, i + W + 1);
        if (u > 0 && v + 1 < H && close_pair(i, i + W - 1)) edges.emplace_back(i, i + W - 1);
      }
  } else {
    const VoxelNeighbors grid(cloud, cfg.neighbor_radius_m);
    for (int i : valid) {
      if (excluded[i]) continue;
      grid.for_each(i, [&](int j) {
        if (j > i && close_pair(i, j)) edges.emplace_back(i, j);
      });
    }
  }
  const bool use_color = cfg.use_color && cloud.rgba.size() == n;
  auto rgb = [&](int i) {
    const std::uint32_t c = cloud.rgba[i];
    return Eigen::Vector3f(float((c >> 16) & 0xFF), float((c >> 8) & 0xFF), float(c & 0xFF));
  };
  UnionFind patches(n);
  for (const auto& [a, b] : edges) {
    const Eigen::Vector3f& na = normals[a];
    const Eigen::Vector3f& nb = normals[b];
    const Eigen::Vector3f d = (cloud.points[a] - cloud.points[b]).normalized();
    if (use_color && (rgb(a) - rgb(b)).norm() > cfg.color_edge_threshold) continue;
    if (na.dot(nb) > cos_smooth && (na - nb).dot(d) >= -cfg.concavity_tolerance) patches.unite(a, b);
  }
  // Patch statistics.
  std::unordered_map<int, int> patch_index;
  std::vector<Eigen::Vector3f> centroid, normal_sum, color_sum;
  std::vector<int> patch_size;
  std::vector<int> patch_of(n, -1);
  for (int i : valid) {
    if (excluded[i]) continue;
    const int root = patches.find(i);
    auto it = patch_index.find(root);
    int k;
    if (it == patch_index.end()) {
      k = static_cast<int>(centroid.size());
      patch_index.emplace(root, k);
      centroid.push_back(Eigen::Vector3f::Zero());
      normal_sum.push_back(Eigen::Vector3f::Zero());
      color_sum.push_back(Eigen::Vector3f::Zero());
      patch_size.push_back(0);
    } else {
      k = it->second;
    }
    patch_of[i] = k;
    centroid[k] += cloud.points[i];
    normal_sum[k] += normals[i];
    if (use_color) color_sum[k] += rgb(i);
    ++patch_size[k];
  }
  const int np = static_cast<int>(centroid.size());
  for (int k = 0; k < np; ++k) {
    centroid[k] /= static_cast<float>(patch_size[k]);
    color_sum[k] /= static_cast<float>(patch_size[k]);
    normal_sum[k].normalize();
  }
  // ---- stage 2: merge adjacent patches joined convexly (LCCP's criterion on patch centroids and
  // normals); small patches do not vote, they join their best-connected neighbour afterwards.
  // Per adjacent patch pair: boundary edge count and the mean local convexity
  // (n_P - n_Q)·(p_a - p_b)/|p_a - p_b| over the boundary edges (a in P, b in Q), P < Q.
  std::unordered_map<std::uint64_t, int> boundary;
  std::unordered_map<std::uint64_t, double> convexity;
  for (const auto& [a0, b0] : edges) {
    int a = a0, b = b0;
    int pa = patch_of[a], pb = patch_of[b];
    if (pa < 0 || pb < 0 || pa == pb) continue;
    if (pa > pb) {
      std::swap(pa, pb);
      std::swap(a, b);
    }
    const std::uint64_t key = (std::uint64_t(pa) << 32) | std::uint64_t(pb);
    ++boundary[key];
    const Eigen::Vector3f d = (cloud.points[a] - cloud.points[b]).normalized();
    convexity[key] += (normal_sum[pa] - normal_sum[pb]).dot(d);
  }
  const float cos_patch_smooth = static_cast<float>(std::cos(cfg.patch_smooth_angle_deg * M_PI / 180.0));
  UnionFind merged(np);
  std::vector<std::tuple<std::uint64_t, int>> pairs(boundary.begin(), boundary.end());
  std::sort(pairs.begin(), pairs.end());  // deterministic order
  for (const auto& [key, count] : pairs) {
    const int pa = static_cast<int>(key >> 32), pb = static_cast<int>(key & 0xFFFFFFFFu);
    if (patch_size[pa] < cfg.min_patch_points || patch_size[pb] < cfg.min_patch_points) continue;
    if (count < cfg.min_boundary_edges) continue;
    const Eigen::Vector3f& na = normal_sum[pa];
    const Eigen::Vector3f& nb = normal_sum[pb];
    const bool convex = convexity[key] / count > cfg.patch_concavity_tolerance;
    const bool smooth = na.dot(nb) > cos_patch_smooth;
    // Parallel patches of different colour stay apart (thin objects lying on others).
    const bool same_color = !use_color || (color_sum[pa] - color_sum[pb]).norm() < cfg.patch_color_threshold;
    if ((convex && (same_color || !smooth)) || (smooth && same_color)) merged.unite(pa, pb);
  }
  // Small patches: attach to the large neighbour with the longest shared boundary.
  std::vector<int> best_neighbor(np, -1), best_count(np, 0);
  for (const auto& [key, count] : pairs) {
    const int pa = static_cast<int>(key >> 32), pb = static_cast<int>(key & 0xFFFFFFFFu);
    for (auto [small, big] : {std::pair<int, int>{pa, pb}, std::pair<int, int>{pb, pa}}) {
      if (patch_size[small] < cfg.min_patch_points && patch_size[big] >= cfg.min_patch_points &&
          count > best_count[small]) {
        best_count[small] = count;
        best_neighbor[small] = big;
      }
    }
  }
  std::vector<int> segment_of_patch(np);
  for (int k = 0; k < np; ++k) {
    const int host = (patch_size[k] < cfg.min_patch_points && best_neighbor[k] >= 0) ? best_neighbor[k] : k;
    segment_of_patch[k] = merged.find(host);
  }
  std::unordered_map<int, std::vector<int>> comps;
  for (int i : valid)
    if (!excluded[i]) comps[segment_of_patch[patch_of[i]]].push_back(i);
  std::vector<std::vector<int>*> segs;
  for (auto& [root, members] : comps)
    if (static_cast<int>(members.size()) >= cfg.min_segment_points) segs.push_back(&members);
  std::sort(segs.begin(), segs.end(), [](const auto* a, const auto* b) {
    return a->size() != b->size() ? a->size() > b->size() : a->front() < b->front();
  });
  for (std::size_t s = 0; s < segs.size(); ++s)
    for (int i : *segs[s]) out.labels[i] = static_cast<std::uint32_t>(2 + s);
  out.num_segments = static_cast<int>(segs.size());
  return out;
}

double mean_best_match_iou(const std::vector<std::uint32_t>& truth,
                           const std::vector<std::uint32_t>& pred, std::uint32_t min_gt) {
  std::unordered_map<std::uint32_t, std::size_t> gt_size, pred_size;
  std::unordered_map<std::uint64_t, std::size_t> inter;
  for (std::size_t i = 0; i < truth.size() && i < pred.size(); ++i) {
    if (truth[i] >= min_gt) ++gt_size[truth[i]];
    if (pred[i] >= 2) ++pred_size[pred[i]];
    if (truth[i] >= min_gt && pred[i] >= 2) ++inter[(std::uint64_t(truth[i]) << 32) | pred[i]];
  }
  if (gt_size.empty()) return 0.0;
  double sum = 0.0;
  for (const auto& [g, gs] : gt_size) {
    double best = 0.0;
    for (const auto& [key, is] : inter) {
      if ((key >> 32) != g) continue;
      const std::size_t ps = pred_size[static_cast<std::uint32_t>(key & 0xFFFFFFFFu)];
      best = std::max(best, double(is) / double(gs + ps - is));
    }
    sum += best;
  }
  return sum / gt_size.size();
}

}  // namespace opo
