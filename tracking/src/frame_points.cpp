#include "frame_points.h"

#include <algorithm>
#include <cmath>

namespace opo::tracking {
namespace {

float grey_of(const std::uint8_t* rgb) { return (0.299f * rgb[0] + 0.587f * rgb[1] + 0.114f * rgb[2]) / 255.0f; }

}  // namespace

GreyImage grey_image(const RgbdFrame& f, int blur) {
  GreyImage im;
  if (f.color.rgb.empty() || f.color.width != f.depth.width || f.color.height != f.depth.height) return im;
  im.W = f.color.width;
  im.H = f.color.height;
  const std::size_t n = static_cast<std::size_t>(im.W) * im.H;
  std::vector<float> raw(n), tmp(n);
  for (std::size_t i = 0; i < n; ++i)
    raw[i] = grey_of(f.color.rgb.data() + 3 * i);
  // Separable box blur of radius `blur`.
  im.g.assign(n, 0.0f);
  for (int y = 0; y < im.H; ++y)
    for (int x = 0; x < im.W; ++x) {
      float acc = 0;
      int c = 0;
      for (int d = -blur; d <= blur; ++d) {
        const int xx = x + d;
        if (xx < 0 || xx >= im.W) continue;
        acc += raw[static_cast<std::size_t>(y) * im.W + xx];
        ++c;
      }
      tmp[static_cast<std::size_t>(y) * im.W + x] = acc / c;
    }
  for (int y = 0; y < im.H; ++y)
    for (int x = 0; x < im.W; ++x) {
      float acc = 0;
      int c = 0;
      for (int d = -blur; d <= blur; ++d) {
        const int yy = y + d;
        if (yy < 0 || yy >= im.H) continue;
        acc += tmp[static_cast<std::size_t>(yy) * im.W + x];
        ++c;
      }
      im.g[static_cast<std::size_t>(y) * im.W + x] = acc / c;
    }
  im.gx.assign(n, 0.0f);
  im.gy.assign(n, 0.0f);
  for (int y = 1; y < im.H - 1; ++y)
    for (int x = 1; x < im.W - 1; ++x) {
      const std::size_t k = static_cast<std::size_t>(y) * im.W + x;
      im.gx[k] = 0.5f * (im.g[k + 1] - im.g[k - 1]);
      im.gy[k] = 0.5f * (im.g[k + im.W] - im.g[k - im.W]);
    }
  return im;
}

std::vector<SourcePoint> sample_points(const RgbdFrame& f, const PinholeCamera& K, int stride, int baseline, double zmin,
                                       double zmax, const std::vector<int>& level_stride) {
  std::vector<SourcePoint> out;
  const int W = f.depth.width, H = f.depth.height;
  auto point = [&](int u, int v, Eigen::Vector3f* p) {
    if (u < 0 || v < 0 || u >= W || v >= H) return false;
    const float z = f.depth.at(u, v);
    if (!(z >= zmin && z <= zmax)) return false;
    *p = Eigen::Vector3f(static_cast<float>((u - K.cx) * z / K.fx), static_cast<float>((v - K.cy) * z / K.fy), z);
    return true;
  };
  const int off = stride / 2;
  for (int v = off; v < H; v += stride) {
    for (int u = off; u < W; u += stride) {
      Eigen::Vector3f p, l, r, t, b;
      if (!point(u, v, &p)) continue;
      // Baseline growing with depth: the axial noise grows with z^2, the pixel footprint with z.
      const int B = std::min(4 * baseline, std::max(baseline, static_cast<int>(std::lround(baseline * p.z() / 1.5f))));
      if (!point(u - B, v, &l) || !point(u + B, v, &r) || !point(u, v - B, &t) || !point(u, v + B, &b)) continue;
      const float jump = 0.04f * p.z() * B;  // discontinuity test on both sides
      if (std::abs(l.z() - p.z()) > jump || std::abs(r.z() - p.z()) > jump || std::abs(t.z() - p.z()) > jump ||
          std::abs(b.z() - p.z()) > jump)
        continue;
      Eigen::Vector3f n = (r - l).cross(b - t);
      const float len = n.norm();
      if (!(len > 0)) continue;
      n /= len;
      if (n.dot(p) > 0) n = -n;
      if (std::abs(n.dot(p.normalized())) < 0.15f) continue;  // grazing: unreliable
      int mask = 0;
      for (std::size_t lv = 0; lv < level_stride.size(); ++lv) {
        const int s = std::max(level_stride[lv], stride);
        if ((u - off) % s == 0 && (v - off) % s == 0) mask |= 1 << lv;
      }
      float inten = -1.0f;
      if (!f.color.rgb.empty() && f.color.width == W && f.color.height == H) {
        const std::size_t k = 3 * (static_cast<std::size_t>(v) * W + u);
        inten = grey_of(f.color.rgb.data() + k);
      }
      out.push_back({p, n, mask, inten});
    }
  }
  return out;
}


bool depth_agrees(const DepthImage& d, double u, double v, double z, int r, double tol_m) {
  const int x = static_cast<int>(std::lround(u)), y = static_cast<int>(std::lround(v));
  if (x - r < 0 || y - r < 0 || x + r >= d.width || y + r >= d.height) return false;
  const float tol = static_cast<float>(tol_m + 0.01 * z * z);
  const int dx[5] = {0, -r, r, -r, r}, dy[5] = {0, -r, -r, r, r};
  for (int k = 0; k < 5; ++k) {
    const float zz = d.at(x + dx[k], y + dy[k]);
    if (!(std::abs(zz - static_cast<float>(z)) < tol)) return false;
  }
  return true;
}

}  // namespace opo::tracking
