#include "opo/mapping/object_sdf.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

#include "opo/core/geometry.h"
#include "opo/mapping/object_map.h"

namespace opo {

ObjectSdf::ObjectSdf(const GravityBox& box, double voxel, double trunc, double margin)
    : voxel_(voxel), trunc_(trunc) {
  // Axis-aligned bounds of the (yawed) box, inflated.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e18), hi = -lo;
  for (const auto& c : box.corners()) {
    lo = lo.cwiseMin(c);
    hi = hi.cwiseMax(c);
  }
  lo -= Eigen::Vector3d::Constant(margin);
  hi += Eigen::Vector3d::Constant(margin);
  origin_ = lo;
  nx_ = std::max(1, static_cast<int>(std::ceil((hi.x() - lo.x()) / voxel)));
  ny_ = std::max(1, static_cast<int>(std::ceil((hi.y() - lo.y()) / voxel)));
  nz_ = std::max(1, static_cast<int>(std::ceil((hi.z() - lo.z()) / voxel)));
  const std::size_t n = static_cast<std::size_t>(nx_) * ny_ * nz_;
  sdf_.assign(n, static_cast<float>(trunc));
  weight_.assign(n, 0.0f);
  free_hits_.assign(n, 0);
  surface_hits_.assign(n, 0);
  measured_.assign(n, 0);
}

void ObjectSdf::cover(const GravityBox& box, double margin) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e18), hi = -lo;
  for (const auto& c : box.corners()) {
    lo = lo.cwiseMin(c);
    hi = hi.cwiseMax(c);
  }
  const Eigen::Vector3d a = (lo - Eigen::Vector3d::Constant(margin) - origin_) / voxel_;
  const Eigen::Vector3d b = (hi + Eigen::Vector3d::Constant(margin) - origin_) / voxel_;
  const Eigen::Vector3i n(nx_, ny_, nz_);
  Eigen::Vector3i l, h;
  for (int k = 0; k < 3; ++k) {
    l[k] = std::min(0, static_cast<int>(std::floor(a[k])));
    h[k] = std::max(n[k], static_cast<int>(std::ceil(b[k])));
  }
  if (l == Eigen::Vector3i::Zero() && h == n) return;
  const Eigen::Vector3i m = h - l;
  const std::size_t total = static_cast<std::size_t>(m.x()) * m.y() * m.z();
  std::vector<float> sdf(total, static_cast<float>(trunc_)), weight(total, 0.0f);
  std::vector<std::uint16_t> fh(total, 0), sh(total, 0), ms(total, 0);
  for (int z = 0; z < nz_; ++z)
    for (int y = 0; y < ny_; ++y)
      for (int x = 0; x < nx_; ++x) {
        const int i = index(x, y, z);
        const std::size_t j = (static_cast<std::size_t>(z - l.z()) * m.y() + (y - l.y())) * m.x() + (x - l.x());
        sdf[j] = sdf_[i];
        weight[j] = weight_[i];
        fh[j] = free_hits_[i];
        sh[j] = surface_hits_[i];
        ms[j] = measured_[i];
      }
  origin_ += voxel_ * l.cast<double>();
  nx_ = m.x();
  ny_ = m.y();
  nz_ = m.z();
  sdf_.swap(sdf);
  weight_.swap(weight);
  free_hits_.swap(fh);
  surface_hits_.swap(sh);
  measured_.swap(ms);
}

bool ObjectSdf::cell_of(const Eigen::Vector3d& p, int* x, int* y, int* z) const {
  const Eigen::Vector3d c = (p - origin_) / voxel_;
  *x = static_cast<int>(std::floor(c.x()));
  *y = static_cast<int>(std::floor(c.y()));
  *z = static_cast<int>(std::floor(c.z()));
  return *x >= 0 && *y >= 0 && *z >= 0 && *x < nx_ && *y < ny_ && *z < nz_;
}

void ObjectSdf::integrate(const DepthImage& depth, const std::vector<std::uint8_t>& mask, const PinholeCamera& K,
                          const Eigen::Isometry3d& T_wc, double depth_noise_per_m) {
  const Eigen::Isometry3d T_cw = T_wc.inverse();
  const Eigen::Matrix3d R = T_cw.linear();
  const Eigen::Vector3d t = T_cw.translation();
  const float tr = static_cast<float>(trunc_);
  const double s0_sq = voxel_ * voxel_ / 12.0;  // a voxel's quantisation variance
  // Summed-area table of the mask: a ray through a voxel's centre that misses the object may
  // still cross the object inside the voxel (a thin part, a silhouette, a top edge); the voxel
  // counts as observed free only when no masked pixel lies within its image footprint.
  const int W = depth.width, H = depth.height;
  std::vector<int> sat(static_cast<std::size_t>(W + 1) * (H + 1), 0);
  for (int v = 0; v < H; ++v) {
    int row = 0;
    for (int u = 0; u < W; ++u) {
      row += mask[static_cast<std::size_t>(v) * W + u] ? 1 : 0;
      sat[static_cast<std::size_t>(v + 1) * (W + 1) + u + 1] = sat[static_cast<std::size_t>(v) * (W + 1) + u + 1] + row;
    }
  }
  auto masked_near = [&](int u, int v, int r) {
    const int u0 = std::max(0, u - r), v0 = std::max(0, v - r), u1 = std::min(W, u + r + 1), v1 = std::min(H, v + r + 1);
    const auto at = [&](int uu, int vv) { return sat[static_cast<std::size_t>(vv) * (W + 1) + uu]; };
    return at(u1, v1) - at(u0, v1) - at(u1, v0) + at(u0, v0) > 0;
  };
  for (int z = 0; z < nz_; ++z)
    for (int y = 0; y < ny_; ++y) {
      const Eigen::Vector3d row0 = origin_ + voxel_ * Eigen::Vector3d(0.5, y + 0.5, z + 0.5);
      Eigen::Vector3d pc = R * row0 + t;
      const Eigen::Vector3d step = R.col(0) * voxel_;
      for (int x = 0; x < nx_; ++x, pc += step) {
        if (pc.z() <= 0.1) continue;
        const int u = static_cast<int>(K.fx * pc.x() / pc.z() + K.cx), v = static_cast<int>(K.fy * pc.y() / pc.z() + K.cy);
        if (u < 0 || v < 0 || u >= depth.width || v >= depth.height) continue;
        const std::size_t pix = static_cast<std::size_t>(v) * depth.width + u;
        const float zm = depth.depth_m[pix];
        if (!(zm > 0.0f) || !std::isfinite(zm)) continue;
        const float d = zm - static_cast<float>(pc.z());  // > 0: voxel in front of the surface
        const int i = index(x, y, z);
        const double sigma = depth_noise_per_m * zm * zm;
        if (d > tr) {  // the ray passed through this voxel: observed free (when beyond the noise)
          if (d <= 3.0 * sigma) continue;
          const int r = static_cast<int>(std::ceil(0.5 * voxel_ * K.fx / pc.z()));
          if (!masked_near(u, v, r) && free_hits_[i] < 65535) ++free_hits_[i];
          continue;
        }
        if (!mask[pix] || d < -tr) continue;  // another surface, or hidden behind this one
        const float w = weight_[i];
        const float wm = static_cast<float>(s0_sq / (s0_sq + sigma * sigma));
        sdf_[i] = (sdf_[i] * w + d * wm) / (w + wm);
        weight_[i] = std::min(w + wm, 100.0f);
        if (measured_[i] < 65535) ++measured_[i];
        if (std::abs(d) < 0.5f * voxel_ && surface_hits_[i] < 65535) ++surface_hits_[i];
      }
    }
}

bool ObjectSdf::is_surface(int i) const {
  return measured_[i] >= 2 && std::abs(sdf_[i]) < 0.5 * voxel_ && free_hits_[i] <= surface_hits_[i];
}

std::vector<Eigen::Vector3i> ObjectSdf::surface_voxels() const {
  std::vector<Eigen::Vector3i> out;
  for (int z = 0; z < nz_; ++z)
    for (int y = 0; y < ny_; ++y)
      for (int x = 0; x < nx_; ++x)
        if (is_surface(index(x, y, z))) out.emplace_back(x, y, z);
  return out;
}

Eigen::Vector3f ObjectSdf::centre_of(const Eigen::Vector3i& v) const {
  return (origin_ + voxel_ * (v.cast<double>() + Eigen::Vector3d::Constant(0.5))).cast<float>();
}

std::vector<Eigen::Vector3f> ObjectSdf::centres_of(const std::vector<Eigen::Vector3i>& voxels) const {
  std::vector<Eigen::Vector3f> out;
  out.reserve(voxels.size());
  for (const auto& v : voxels) out.push_back(centre_of(v));
  return out;
}

std::vector<Eigen::Vector3f> ObjectSdf::surface_points() const { return centres_of(surface_voxels()); }

bool ObjectSdf::gradient(int x, int y, int z, Eigen::Vector3d* g) const {
  const int c[3] = {x, y, z};
  const int dims[3] = {nx_, ny_, nz_};
  const double s0 = sdf_[index(x, y, z)];
  for (int a = 0; a < 3; ++a) {
    int lo[3] = {x, y, z}, hi[3] = {x, y, z};
    --lo[a];
    ++hi[a];
    const bool has_lo = c[a] > 0 && weight_[index(lo[0], lo[1], lo[2])] > 0.0f;
    const bool has_hi = c[a] + 1 < dims[a] && weight_[index(hi[0], hi[1], hi[2])] > 0.0f;
    if (has_lo && has_hi) (*g)[a] = 0.5 * (sdf_[index(hi[0], hi[1], hi[2])] - sdf_[index(lo[0], lo[1], lo[2])]);
    else if (has_hi) (*g)[a] = sdf_[index(hi[0], hi[1], hi[2])] - s0;
    else if (has_lo) (*g)[a] = s0 - sdf_[index(lo[0], lo[1], lo[2])];
    else return false;
  }
  *g /= voxel_;
  return g->squaredNorm() > 1e-12;
}

std::vector<Eigen::Vector3f> ObjectSdf::surface_normals(int stride) const {
  return normals_of(surface_voxels(), stride);
}

std::vector<Eigen::Vector3f> ObjectSdf::normals_of(const std::vector<Eigen::Vector3i>& voxels, int stride) const {
  constexpr int kRadius = 2;       // neighbourhood: 5 x 5 x 5 voxels
  constexpr int kMinNeighbours = 8;
  constexpr double kMaxFlatness = 0.1;  // smallest / middle eigenvalue of a plane's scatter
  stride = std::max(1, stride);
  std::vector<Eigen::Vector3f> out;
  out.reserve(voxels.size() / stride + 1);
  for (std::size_t k = 0; k < voxels.size(); k += stride) {
    const int x = voxels[k].x(), y = voxels[k].y(), z = voxels[k].z();
    Eigen::Vector3d g;
    if (!gradient(x, y, z, &g)) {
      out.push_back(Eigen::Vector3f::Zero());
      continue;
    }
    const Eigen::Vector3d step = g / g.squaredNorm();  // voxel centre -> zero crossing: -sdf * step
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    int n = 0;
    for (int dz = -kRadius; dz <= kRadius; ++dz)
      for (int dy = -kRadius; dy <= kRadius; ++dy)
        for (int dx = -kRadius; dx <= kRadius; ++dx) {
          const int xx = x + dx, yy = y + dy, zz = z + dz;
          if (xx < 0 || yy < 0 || zz < 0 || xx >= nx_ || yy >= ny_ || zz >= nz_) continue;
          const int i = index(xx, yy, zz);
          if (!is_surface(i)) continue;
          const Eigen::Vector3d q = voxel_ * Eigen::Vector3d(dx, dy, dz) - sdf_[i] * step;
          sum += q;
          scatter += q * q.transpose();
          ++n;
        }
    if (n < kMinNeighbours) {
      out.push_back(Eigen::Vector3f::Zero());
      continue;
    }
    const Eigen::Vector3d mean = sum / n;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(scatter / n - mean * mean.transpose());
    out.push_back(es.eigenvalues()(0) > kMaxFlatness * es.eigenvalues()(1) ? Eigen::Vector3f::Zero()
                                                                             : Eigen::Vector3f(es.eigenvectors().col(0).cast<float>()));
  }
  return out;
}

bool ObjectSdf::observed_free(const Eigen::Vector3d& p) const {
  int x, y, z;
  if (!cell_of(p, &x, &y, &z)) return false;
  const int i = index(x, y, z);
  return free_hits_[i] > surface_hits_[i] + 1;
}

double ObjectSdf::sdf(const Eigen::Vector3d& p) const {
  int x, y, z;
  if (!cell_of(p, &x, &y, &z)) return trunc_;
  return sdf_[index(x, y, z)];
}

NormalYaw ObjectSdf::fit(GravityBox* box, Ellipsoid* ell, double q, double min_normal_support,
                         bool* yaw_from_faces) const {
  const std::vector<Eigen::Vector3i> voxels = surface_voxels();  // one pass over the grid
  const std::vector<Eigen::Vector3f> pts = centres_of(voxels);
  // At least this many near-vertical normals before their directions decide the yaw.
  constexpr int kMinFaceNormals = 50;
  // The normals of at most about 4000 evenly strided surface voxels.
  const NormalYaw faces = dominant_normal_yaw(normals_of(voxels, static_cast<int>(voxels.size() / 4000) + 1));
  const bool use_faces = faces.normals >= kMinFaceNormals && faces.support >= min_normal_support;
  if (yaw_from_faces) *yaw_from_faces = use_faces;
  *box = use_faces ? fit_gravity_box_at_yaw(pts, faces.yaw_rad, q) : fit_gravity_box(pts, q);
  ell->center = box->center;
  ell->rotation = box->rotation();
  ell->radii = 0.5 * box->extent;
  if (pts.size() < 20) return faces;
  // Linear least squares for u = (1/a², 1/b², 1/c²): sum (u · q²) = 1 in the box frame.
  Eigen::MatrixXd A(pts.size(), 3);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d l = ell->rotation.transpose() * (pts[i].cast<double>() - ell->center);
    A.row(i) = l.cwiseProduct(l).transpose();
  }
  const Eigen::Vector3d u = A.colPivHouseholderQr().solve(Eigen::VectorXd::Ones(pts.size()));
  if (u.minCoeff() > 0) {
    const Eigen::Vector3d r = u.cwiseSqrt().cwiseInverse();
    // Keep the quadric within reason of the box (a one-sided view can make it degenerate).
    ell->radii = r.cwiseMin(box->extent).cwiseMax(0.25 * box->extent);
  }
  // Free-space evidence: shrink while more than 10 % of interior samples are observed free.
  for (int it = 0; it < 10; ++it) {
    int inside = 0, free = 0;
    for (int a = 0; a < 12; ++a)
      for (int e = -2; e <= 2; ++e)
        for (double s : {0.5, 0.8}) {
          const Eigen::Vector3d p = ell->center + s * (ell->surface_point(a * M_PI / 6, e * M_PI / 6) - ell->center);
          ++inside;
          free += observed_free(p);
        }
    if (free <= 0.1 * inside) break;
    ell->radii *= 0.95;
  }
  return faces;
}

}  // namespace opo
