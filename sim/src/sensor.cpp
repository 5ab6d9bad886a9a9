#include "opo/sim/sensor.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>

#include "opo/sim/robot_body.h"

namespace opo {

double pixel_motion_px(const PinholeCamera& K, const Eigen::Vector3d& p, const CameraTwist& tw, double exposure_s) {
  if (!(p.z() > 1e-6)) return 0.0;
  // A static world point seen from a moving camera moves with -(v + w x p) in the camera frame.
  const Eigen::Vector3d pd = -(tw.linear_mps + tw.angular_radps.cross(p));
  const double iz = 1.0 / p.z();
  const double du = K.fx * (pd.x() * iz - p.x() * pd.z() * iz * iz);
  const double dv = K.fy * (pd.y() * iz - p.y() * pd.z() * iz * iz);
  return std::hypot(du, dv) * exposure_s;
}

namespace {

// Flat per-instance colours (walls/floor grey, robot dark), deterministic from the id.
Eigen::Vector3f instance_colour(std::uint16_t id) {
  if (id == 0) return {0.75f, 0.74f, 0.70f};
  if (id == kRobotLabel) return {0.15f, 0.15f, 0.17f};
  std::uint32_t h = id * 2654435761u;
  const auto c = [&](int s) { return 0.35f + 0.6f * static_cast<float>((h >> s) & 0xFF) / 255.0f; };
  return {c(0), c(8), c(16)};
}

}  // namespace

RgbdFrame apply_sensor_model(const RenderOutput& r, const PinholeCamera& K, const CameraTwist& tw,
                             const SensorModelConfig& cfg, std::uint64_t frame_index, double timestamp_s,
                             SensorStats* stats) {
  RgbdFrame f;
  f.timestamp_s = timestamp_s;
  const std::size_t n = static_cast<std::size_t>(r.width) * r.height;
  f.depth.width = f.color.width = r.width;
  f.depth.height = f.color.height = r.height;
  f.depth.depth_m.assign(n, 0.0f);
  f.color.rgb.assign(3 * n, 0);
  f.instance_mask.assign(n, 0);
  std::mt19937_64 rng(cfg.seed * 0x9E3779B97F4A7C15ull + frame_index);
  std::normal_distribution<float> gauss(0.0f, 1.0f);
  std::uniform_real_distribution<float> uni(0.0f, 1.0f);
  SensorStats st;
  const bool moving = tw.linear_mps.squaredNorm() + tw.angular_radps.squaredNorm() > 0;
  for (int v = 0; v < r.height; ++v)
    for (int u = 0; u < r.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * r.width + u;
      const float z = r.depth_m[i];
      const std::uint16_t id = r.labels[i];
      if (id == kRobotLabel && z > 0) ++st.robot_pixels;
      // Colour: diffuse shading under a fixed light (no texture); black where nothing was hit.
      if (z > 0) {
        const Eigen::Vector3f c = instance_colour(id) * (0.35f + 0.65f * (r.shade.empty() ? r.cos_incidence[i] : r.shade[i]));
        for (int k = 0; k < 3; ++k) f.color.rgb[3 * i + k] = static_cast<std::uint8_t>(std::clamp(c[k] * 255.0f, 0.0f, 255.0f));
      }
      if (!(z > 0)) continue;
      if (z < cfg.min_range_m || z > cfg.max_range_m) {
        ++st.out_of_range;
        continue;
      }
      const float ci = r.cos_incidence[i];
      if (ci < cfg.dropout_cos ||
          (ci < 2 * cfg.dropout_cos && uni(rng) < (2 * cfg.dropout_cos - ci) / cfg.dropout_cos)) {
        ++st.grazing;
        continue;
      }
      double sigma = cfg.noise_coeff_per_m * z * z;
      if (moving) {
        const Eigen::Vector3d p((u + 0.5 - K.cx) / K.fx * z, (v + 0.5 - K.cy) / K.fy * z, z);
        const double m = pixel_motion_px(K, p, tw, cfg.exposure_s);
        st.max_image_motion_px = std::max(st.max_image_motion_px, m);
        if (m > cfg.blur_invalid_px) {
          ++st.blurred_invalid;
          continue;
        }
        if (m > cfg.blur_noisy_px) {
          ++st.blurred_noisy;
          sigma *= m / cfg.blur_noisy_px;
        }
      }
      f.depth.depth_m[i] = static_cast<float>(z + sigma * gauss(rng));
      // Masks stand in for an instance detector: objects only, never the robot or the room.
      if (id != kRobotLabel) f.instance_mask[i] = id;
      ++st.valid;
    }
  if (cfg.report_truncated) {
    std::vector<std::uint16_t> truncated;
    const int b = cfg.truncation_border_px;
    for (int v = 0; v < r.height; ++v) {
      const bool edge_row = v < b || v >= r.height - b;
      for (int u = 0; u < r.width; u = (edge_row || u + 1 < b || u + 1 >= r.width - b) ? u + 1 : r.width - b) {
        const std::uint16_t id = r.labels[static_cast<std::size_t>(v) * r.width + u];
        if (id != 0 && id != kRobotLabel && std::find(truncated.begin(), truncated.end(), id) == truncated.end())
          truncated.push_back(id);
      }
    }
    f.truncated_ids = truncated;
    st.truncated_instances = static_cast<int>(truncated.size());
  }
  if (stats) *stats = st;
  return f;
}

int remove_robot_pixels(const RenderOutput& r, int pad, RgbdFrame* f) {
  const int W = r.width, H = r.height;
  if (f->depth.width != W || f->depth.height != H) return 0;
  // Separable dilation of the robot's label: rows first, then columns.
  const std::size_t n = static_cast<std::size_t>(W) * H;
  // Plain arrays: GCC 12 at -O3 warns (-Wfree-nonheap-object, falsely) on two byte vectors here.
  const std::unique_ptr<std::uint8_t[]> row(new std::uint8_t[n]()), grown(new std::uint8_t[n]());
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u)
      if (r.labels[static_cast<std::size_t>(v) * W + u] == kRobotLabel)
        for (int x = std::max(0, u - pad); x <= std::min(W - 1, u + pad); ++x) row[static_cast<std::size_t>(v) * W + x] = 1;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u)
      if (row[static_cast<std::size_t>(v) * W + u])
        for (int y = std::max(0, v - pad); y <= std::min(H - 1, v + pad); ++y) grown[static_cast<std::size_t>(y) * W + u] = 1;
  int cleared = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!grown[i]) continue;
    if (f->depth.depth_m[i] > 0) ++cleared;
    f->depth.depth_m[i] = 0.0f;
    if (i < f->instance_mask.size()) f->instance_mask[i] = 0;
  }
  return cleared;
}

}  // namespace opo
