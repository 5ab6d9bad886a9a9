#include "surfel_model.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace opo::tracking {


void SurfelModel::fuse(const std::vector<SourcePoint>& pts, const Eigen::Isometry3d& T) {
  const float inv = static_cast<float>(1.0 / cfg_.model_voxel_m);
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  const float vox = static_cast<float>(cfg_.model_voxel_m);
  for (const auto& s : pts) {
    const Eigen::Vector3f p = R * s.p + t, n = R * s.n;
    // Merge along the viewing ray into an existing surfel of the same surface within the depth
    // noise (otherwise noisy depth builds a slab of surfels several voxels thick, whose front the
    // rendering would pick: a bias towards the camera that the fusion then feeds back).
    const float z = s.p.z();
    const float sigma = static_cast<float>(cfg_.noise_floor_m + cfg_.noise_coeff_per_m * z * z);
    const Eigen::Vector3f ray = (p - t).normalized();
    const int steps = std::min(4, static_cast<int>(2.0f * sigma / vox));
    std::uint32_t merge = std::numeric_limits<std::uint32_t>::max();
    for (int k = 1; k <= steps && merge == std::numeric_limits<std::uint32_t>::max(); ++k) {
      for (const float sgn : {-1.0f, 1.0f}) {
        const auto f = model_.find(voxel_key(p + sgn * k * vox * ray, inv));
        if (f == model_.end()) continue;
        const Surfel& c = surfels_[f->second];
        if (c.n.dot(n) > 0.7f && std::abs(c.n.dot(p - c.p)) < 2.0f * sigma) {
          merge = f->second;
          break;
        }
      }
    }
    const std::uint64_t key = voxel_key(p, inv);
    const bool voxel_empty = model_.find(key) == model_.end();
    if (voxel_empty && merge != std::numeric_limits<std::uint32_t>::max()) {
      update(surfels_[merge], p, n, s.intensity);
      continue;
    }
    if (voxel_empty && cfg_.mature_guard_m > 0 && near_frozen_surface(p, n, ray, inv)) continue;
    const auto [it, inserted] = model_.try_emplace(key, static_cast<std::uint32_t>(surfels_.size()));
    if (inserted) {
      surfels_.emplace_back();
      const float binv = inv / kBlockVoxels;
      const std::uint64_t bk = voxel_key(p, binv);
      auto [bit, bnew] = blocks_.try_emplace(bk);
      if (bnew) {
        const float bs = 1.0f / binv;
        bit->second.centre = Eigen::Vector3f((std::floor(p.x() * binv) + 0.5f) * bs, (std::floor(p.y() * binv) + 0.5f) * bs,
                                             (std::floor(p.z() * binv) + 0.5f) * bs);
      }
      bit->second.ids.push_back(it->second);
    }
    update(surfels_[it->second], p, n, s.intensity);
  }
}

// A frozen surfel of the same orientation within mature_guard_m along the ray: the point
// belongs to a surface the model already has, seen from a pose that has drifted off it. A new
// surfel there would be a second copy of the surface that the rendering then mixes with the
// first, and registration would follow the drift instead of pulling it back.
bool SurfelModel::near_frozen_surface(const Eigen::Vector3f& p, const Eigen::Vector3f& n, const Eigen::Vector3f& ray, float inv) const {
  const float vox = static_cast<float>(cfg_.model_voxel_m);
  const int steps = static_cast<int>(std::ceil(cfg_.mature_guard_m / cfg_.model_voxel_m));
  for (int k = 1; k <= steps; ++k)
    for (const float sgn : {-1.0f, 1.0f}) {
      const auto f = model_.find(voxel_key(p + sgn * k * vox * ray, inv));
      if (f == model_.end()) continue;
      const Surfel& c = surfels_[f->second];
      if (c.w >= static_cast<float>(cfg_.max_surfel_weight) && c.n.dot(n) > 0.7f) return true;
    }
  return false;
}

// Running averages; a surfel seen max_surfel_weight times is frozen, so the model does not
// follow the poses it is used to estimate (slow drift through fusion feedback).
void SurfelModel::update(Surfel& m, const Eigen::Vector3f& p, const Eigen::Vector3f& n, float intensity) const {
  const float w = m.w;
  if (w >= static_cast<float>(cfg_.max_surfel_weight)) return;
  m.p = (m.p * w + p) / (w + 1);
  const Eigen::Vector3f nn = m.n * w + n;
  if (nn.norm() > 1e-6f) m.n = nn.normalized();
  m.w = w + 1;
  if (intensity >= 0) m.intensity = m.intensity < 0 ? intensity : (m.intensity * w + intensity) / (w + 1);
}

Reference SurfelModel::render(const PinholeCamera& K, const Eigen::Isometry3d& T) const {
  Reference r;
  const double ds = std::max(1, cfg_.reference_downsample);
  const double bw = K.width / ds, bh = K.height / ds;
  r.W = static_cast<int>(std::ceil(bw * (1 + 2 * cfg_.reference_margin)));
  r.H = static_cast<int>(std::ceil(bh * (1 + 2 * cfg_.reference_margin)));
  r.fx = K.fx / ds;
  r.fy = K.fy / ds;
  r.cx = K.cx / ds + bw * cfg_.reference_margin;
  r.cy = K.cy / ds + bh * cfg_.reference_margin;
  r.idx.assign(static_cast<std::size_t>(r.W) * r.H, -1);
  std::vector<float> zbuf(r.idx.size(), std::numeric_limits<float>::infinity()), wbuf(r.idx.size(), 0.0f);
  const Eigen::Isometry3d Tinv = T.inverse();
  const Eigen::Matrix3f R = Tinv.linear().cast<float>();
  const Eigen::Vector3f t = Tinv.translation().cast<float>();
  const float vox = static_cast<float>(cfg_.model_voxel_m);
  // Conservative culling of whole blocks against the extended view's side planes and range.
  const float rb = static_cast<float>(0.5 * std::sqrt(3.0) * cfg_.model_voxel_m * kBlockVoxels) + 0.05f;
  const float xmin = static_cast<float>(-r.cx / r.fx), xmax = static_cast<float>((r.W - r.cx) / r.fx);
  const float ymin = static_cast<float>(-r.cy / r.fy), ymax = static_cast<float>((r.H - r.cy) / r.fy);
  auto plane_ok = [rb](float a, float b, const Eigen::Vector3f& c, bool x) {  // a*coord + b*z >= -rb*|n|
    const float coord = x ? c.x() : c.y();
    return a * coord + b * c.z() >= -rb * std::sqrt(a * a + b * b);
  };
  std::vector<const Block*> visible;
  for (const auto& [bk, b] : blocks_) {
    const Eigen::Vector3f c = R * b.centre + t;
    if (c.z() < -rb || c.z() > cfg_.max_range_m + 0.5 + rb) continue;
    if (!plane_ok(1, -xmin, c, true) || !plane_ok(-1, xmax, c, true) || !plane_ok(1, -ymin, c, false) ||
        !plane_ok(-1, ymax, c, false))
      continue;
    visible.push_back(&b);
  }
  for (const Block* b : visible)
  for (std::uint32_t sid : b->ids) {
    const Surfel& s = surfels_[sid];
    const Eigen::Vector3f c = R * s.p + t;
    if (c.z() < cfg_.min_range_m * 0.5 || c.z() > cfg_.max_range_m + 0.5) continue;
    if ((R * s.n).dot(c) > 0) continue;  // back-facing
    const double u = r.fx * c.x() / c.z() + r.cx, v = r.fy * c.y() / c.z() + r.cy;
    if (u < -2 || v < -2 || u > r.W + 1 || v > r.H + 1) continue;
    const int rad = std::min(3, static_cast<int>(0.5 * vox * r.fx / c.z()));
    const float tol = static_cast<float>(2.0 * (cfg_.noise_floor_m + cfg_.noise_coeff_per_m * c.z() * c.z()));
    int id = -1;
    for (int dv = -rad; dv <= rad; ++dv) {
      const int y = static_cast<int>(std::floor(v)) + dv;
      if (y < 0 || y >= r.H) continue;
      for (int du = -rad; du <= rad; ++du) {
        const int x = static_cast<int>(std::floor(u)) + du;
        if (x < 0 || x >= r.W) continue;
        const std::size_t k = static_cast<std::size_t>(y) * r.W + x;
        // Nearest surface wins; within the depth noise the better-averaged surfel does.
        const bool nearer = c.z() < zbuf[k] - tol;
        const bool better = !nearer && c.z() < zbuf[k] + tol && s.w > wbuf[k];
        if (nearer || better) {
          wbuf[k] = s.w;
          if (id < 0) {
            id = static_cast<int>(r.p.size());
            r.p.push_back(s.p);
            r.n.push_back(s.n);
            r.intensity.push_back(s.intensity);
          }
          zbuf[k] = c.z();
          r.idx[k] = id;
        }
      }
    }
  }
  return r;
}

// Share of the frame's points (finest level) that lie clearly in front of the rendered model
// surface at the estimated pose - where the map has seen free space. A frame of another
// scene whose floor happens to fit still contradicts the map there.
double SurfelModel::free_space_violation(const std::vector<SourcePoint>& src, const Reference& ref, const Eigen::Isometry3d& T_ref,
                            const Eigen::Isometry3d& T, int mask) const {
  const Eigen::Isometry3f Tc = (T_ref.inverse() * T).cast<float>();
  const Eigen::Isometry3f Tref_inv = T_ref.inverse().cast<float>();
  int with_model = 0, in_front = 0;
  for (const auto& s : src) {
    if (!(s.level_mask & mask)) continue;
    const Eigen::Vector3f c = Tc * s.p;
    if (c.z() <= 0.05f) continue;
    const int u = static_cast<int>(std::lround(ref.fx * c.x() / c.z() + ref.cx));
    const int v = static_cast<int>(std::lround(ref.fy * c.y() / c.z() + ref.cy));
    if (u < 0 || v < 0 || u >= ref.W || v >= ref.H) continue;
    const int id = ref.idx[static_cast<std::size_t>(v) * ref.W + u];
    if (id < 0) continue;
    const float z_model = (Tref_inv * ref.p[id]).z();
    const float sigma = static_cast<float>(cfg_.noise_floor_m + cfg_.noise_coeff_per_m * z_model * z_model);
    ++with_model;
    if (c.z() < z_model - std::max(0.1f, 3.0f * sigma)) ++in_front;
  }
  return with_model > 0 ? static_cast<double>(in_front) / with_model : 0.0;
}

}  // namespace opo::tracking
