// Internal to tracking/: what the tracker takes from a frame - points with normals at the ICP's
// levels and the blurred grey image of the photometric term.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "opo/core/camera.h"
#include "opo/perception/rgbd.h"

namespace opo::tracking {

// Grey image (0..1), box-blurred, with central-difference gradients: the photometric term.
struct GreyImage {
  int W = 0, H = 0;
  std::vector<float> g, gx, gy;
  bool empty() const { return g.empty(); }
  // Bilinear intensity and gradient at (u, v); false outside.
  bool sample(double u, double v, float* i, float* dx, float* dy) const {
    if (!(u >= 1 && v >= 1 && u < W - 2 && v < H - 2)) return false;
    const int x = static_cast<int>(u), y = static_cast<int>(v);
    const float a = static_cast<float>(u - x), b = static_cast<float>(v - y);
    auto bl = [&](const std::vector<float>& im) {
      const std::size_t k = static_cast<std::size_t>(y) * W + x;
      return (1 - a) * (1 - b) * im[k] + a * (1 - b) * im[k + 1] + (1 - a) * b * im[k + W] + a * b * im[k + W + 1];
    };
    *i = bl(g);
    *dx = bl(gx);
    *dy = bl(gy);
    return true;
  }
};

GreyImage grey_image(const RgbdFrame& f, int blur);

struct SourcePoint {
  Eigen::Vector3f p;  // camera frame
  Eigen::Vector3f n;  // camera frame, facing the camera
  int level_mask;     // bit l: used at level l
  float intensity;    // grey 0..1, -1 without colour
};

// Points with normals from the organised depth at `stride` (normals from the neighbours `stride`
// pixels away; depth discontinuities give no point).
std::vector<SourcePoint> sample_points(const RgbdFrame& f, const PinholeCamera& K, int stride, int baseline, double zmin,
                                       double zmax, const std::vector<int>& level_stride);

// Depth at the corners and centre of a (2r+1) box around (u, v) all within a tolerance of z.
bool depth_agrees(const DepthImage& d, double u, double v, double z, int r, double tol_m);

}  // namespace opo::tracking
