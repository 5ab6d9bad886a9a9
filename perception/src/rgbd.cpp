#include "opo/perception/rgbd.h"

#include <cmath>
#include <limits>
#include <unordered_set>

namespace opo {

PointCloud depth_to_cloud(const RgbdFrame& f, const PinholeCamera& cam, double min_r, double max_r) {
  PointCloud c;
  c.width = f.depth.width;
  c.height = f.depth.height;
  const std::size_t n = static_cast<std::size_t>(c.width) * c.height;
  c.points.assign(n, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  const bool color = f.color.width == c.width && f.color.height == c.height && !f.color.rgb.empty();
  if (color) c.rgba.assign(n, 0);
  for (int v = 0; v < c.height; ++v)
    for (int u = 0; u < c.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * c.width + u;
      const float z = f.depth.depth_m[i];
      if (color) {
        const std::uint8_t* p = &f.color.rgb[3 * i];
        c.rgba[i] = 0xFF000000u | (std::uint32_t(p[0]) << 16) | (std::uint32_t(p[1]) << 8) | p[2];
      }
      if (!(z >= min_r && z <= max_r)) continue;
      c.points[i] = cam.backproject({double(u), double(v)}, z).cast<float>();
    }
  return c;
}

std::vector<Eigen::Vector3f> voxel_downsample(const std::vector<Eigen::Vector3f>& pts, double voxel) {
  std::unordered_set<long long> seen;
  std::vector<Eigen::Vector3f> out;
  for (const auto& p : pts) {
    if (!p.allFinite()) continue;
    const Eigen::Vector3i c = (p.cast<double>() / voxel).array().floor().cast<int>();
    if (seen.insert(voxel_cell_key(c.x(), c.y(), c.z())).second) out.push_back(p);
  }
  return out;
}

}  // namespace opo
