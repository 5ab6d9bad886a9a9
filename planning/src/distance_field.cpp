#include "opo/planning/distance_field.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace opo {
namespace {

constexpr double kFar = 1e6;

// Felzenszwalb & Huttenlocher 1-D squared distance transform of f (in cell units), in place.
void edt_1d(std::vector<double>& f, std::vector<double>& d, std::vector<int>& v,
            std::vector<double>& z) {
  const int n = static_cast<int>(f.size());
  auto meet = [&](int q, int p) {
    return ((f[q] + double(q) * q) - (f[p] + double(p) * p)) / (2.0 * q - 2.0 * p);
  };
  int k = 0;
  v[0] = 0;
  z[0] = -std::numeric_limits<double>::infinity();
  z[1] = std::numeric_limits<double>::infinity();
  for (int q = 1; q < n; ++q) {
    double s = meet(q, v[k]);
    while (s <= z[k]) {  // terminates: z[0] = -inf
      --k;
      s = meet(q, v[k]);
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = std::numeric_limits<double>::infinity();
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < q) ++k;
    const int p = v[k];
    d[q] = double(q - p) * (q - p) + f[p];
  }
  f.swap(d);
}

}  // namespace

DistanceField::DistanceField(const std::vector<Eigen::Vector3d>& occupied,
                             const Eigen::Vector3d& min_corner, const Eigen::Vector3d& max_corner,
                             double resolution)
    : origin_(min_corner), resolution_(resolution) {
  const Eigen::Vector3d size = (max_corner - min_corner) / resolution;
  nx_ = std::max(1, static_cast<int>(std::ceil(size.x())));
  ny_ = std::max(1, static_cast<int>(std::ceil(size.y())));
  nz_ = std::max(1, static_cast<int>(std::ceil(size.z())));
  std::vector<double> g(static_cast<std::size_t>(nx_) * ny_ * nz_, kFar);
  auto idx = [&](int x, int y, int z) { return (static_cast<std::size_t>(z) * ny_ + y) * nx_ + x; };
  for (const auto& p : occupied) {
    const Eigen::Vector3d c = (p - origin_) / resolution_;
    const int x = static_cast<int>(std::floor(c.x())), y = static_cast<int>(std::floor(c.y())),
              z = static_cast<int>(std::floor(c.z()));
    if (x < 0 || y < 0 || z < 0 || x >= nx_ || y >= ny_ || z >= nz_) continue;
    if (g[idx(x, y, z)] != 0.0) ++occupied_count_;
    g[idx(x, y, z)] = 0.0;
  }
  const int nmax = std::max({nx_, ny_, nz_});
  std::vector<double> f(nmax), d(nmax), z(nmax + 1);
  std::vector<int> v(nmax);
  auto pass = [&](int n, auto&& index_of) {
    f.resize(n);
    d.resize(n);
    for (int i = 0; i < n; ++i) f[i] = g[index_of(i)];
    edt_1d(f, d, v, z);
    for (int i = 0; i < n; ++i) g[index_of(i)] = f[i];
  };
  for (int zz = 0; zz < nz_; ++zz)
    for (int y = 0; y < ny_; ++y) pass(nx_, [&](int i) { return idx(i, y, zz); });
  for (int zz = 0; zz < nz_; ++zz)
    for (int x = 0; x < nx_; ++x) pass(ny_, [&](int i) { return idx(x, i, zz); });
  for (int y = 0; y < ny_; ++y)
    for (int x = 0; x < nx_; ++x) pass(nz_, [&](int i) { return idx(x, y, i); });
  dist_.resize(g.size());
  for (std::size_t i = 0; i < g.size(); ++i) {
    dist_[i] = static_cast<float>(
        std::max(0.0, std::sqrt(g[i]) * resolution_ - 0.5 * resolution_));
  }
}

double DistanceField::at(int x, int y, int z) const {
  x = std::clamp(x, 0, nx_ - 1);
  y = std::clamp(y, 0, ny_ - 1);
  z = std::clamp(z, 0, nz_ - 1);
  return dist_[(static_cast<std::size_t>(z) * ny_ + y) * nx_ + x];
}

double DistanceField::cell_distance(const Eigen::Vector3d& p) const {
  if (dist_.empty()) return kFar;
  const Eigen::Vector3d c = (p - origin_) / resolution_;
  if (c.minCoeff() < 0 || c.x() >= nx_ || c.y() >= ny_ || c.z() >= nz_) return kFar;
  return at(static_cast<int>(c.x()), static_cast<int>(c.y()), static_cast<int>(c.z()));
}

double DistanceField::distance(const Eigen::Vector3d& p, Eigen::Vector3d* gradient) const {
  if (gradient) gradient->setZero();
  if (dist_.empty()) return kFar;
  // Sample points are cell centres: shift by half a cell.
  const Eigen::Vector3d c = (p - origin_) / resolution_ - Eigen::Vector3d::Constant(0.5);
  if (c.x() < -1 || c.y() < -1 || c.z() < -1 || c.x() > nx_ || c.y() > ny_ || c.z() > nz_) {
    return kFar;
  }
  const int x0 = static_cast<int>(std::floor(c.x())), y0 = static_cast<int>(std::floor(c.y())),
            z0 = static_cast<int>(std::floor(c.z()));
  const double fx = c.x() - x0, fy = c.y() - y0, fz = c.z() - z0;
  double v[2][2][2];
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k) v[i][j][k] = at(x0 + i, y0 + j, z0 + k);
  auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
  const double c00 = lerp(v[0][0][0], v[1][0][0], fx), c10 = lerp(v[0][1][0], v[1][1][0], fx);
  const double c01 = lerp(v[0][0][1], v[1][0][1], fx), c11 = lerp(v[0][1][1], v[1][1][1], fx);
  const double c0 = lerp(c00, c10, fy), c1 = lerp(c01, c11, fy);
  if (gradient) {
    const double dx0 = lerp(v[1][0][0] - v[0][0][0], v[1][1][0] - v[0][1][0], fy);
    const double dx1 = lerp(v[1][0][1] - v[0][0][1], v[1][1][1] - v[0][1][1], fy);
    const double dy0 = c10 - c00, dy1 = c11 - c01;
    (*gradient) << lerp(dx0, dx1, fz), lerp(dy0, dy1, fz), c1 - c0;
    *gradient /= resolution_;
  }
  return lerp(c0, c1, fz);
}

}  // namespace opo
