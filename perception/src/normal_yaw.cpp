#include "opo/perception/normal_yaw.h"

#include <algorithm>
#include <cmath>

#include "opo/core/geometry.h"

namespace opo {

NormalYaw dominant_normal_yaw(const std::vector<Eigen::Vector3f>& normals, double max_tilt_rad, double window_rad,
                              double mode_bandwidth_rad) {
  // Angles of the horizontal normal directions times four: a quarter turn maps to a full turn,
  // so the four faces of a box fall on one direction.
  std::vector<double> psi;
  psi.reserve(normals.size());
  const double min_horizontal = std::cos(max_tilt_rad);
  for (const auto& n : normals) {
    const double norm = n.cast<double>().norm();
    if (!(norm > 1e-9)) continue;
    if (std::hypot(n.x(), n.y()) < min_horizontal * norm) continue;
    psi.push_back(4.0 * std::atan2(n.y(), n.x()));
  }
  NormalYaw out;
  out.normals = static_cast<int>(psi.size());
  if (psi.empty()) return out;
  // Histogram of psi (1 degree of yaw per 4 bins), smoothed over the window: its peak.
  constexpr int kBins = 360;
  std::vector<double> hist(kBins, 0.0);
  auto bin_of = [&](double a) {
    const double u = a / (2.0 * kPi) - std::floor(a / (2.0 * kPi));
    return std::min(kBins - 1, static_cast<int>(u * kBins));
  };
  for (double a : psi) hist[bin_of(a)] += 1.0;
  const int half = std::max(1, static_cast<int>(std::round(4.0 * window_rad / (2.0 * kPi) * kBins)));
  int peak = 0;
  double best = -1.0;
  for (int b = 0; b < kBins; ++b) {
    double sum = 0.0;
    for (int d = -half; d <= half; ++d) sum += hist[(b + d + kBins) % kBins];
    if (sum > best) {
      best = sum;
      peak = b;
    }
  }
  // Circular mean of the angles within the window around the peak, re-centred three times (the
  // peak bin is coarse).
  double centre = (peak + 0.5) * 2.0 * kPi / kBins;
  int inside = 0;
  for (int it = 0; it < 3; ++it) {
    double c = 0.0, s = 0.0;
    inside = 0;
    for (double a : psi) {
      const double d = std::remainder(a - centre, 2.0 * kPi);
      if (std::abs(d) > 4.0 * window_rad) continue;
      c += std::cos(d);
      s += std::sin(d);
      ++inside;
    }
    if (inside == 0) break;
    centre += std::atan2(s, c);
  }
  if (mode_bandwidth_rad > 0) {
    // Mean shift with a Gaussian kernel from there: the mode, not the window's mean, which a
    // lopsided scatter of normals (small parts, edges, the far side of a thin part) drags off.
    const double h = 4.0 * mode_bandwidth_rad;
    for (int it = 0; it < 30; ++it) {
      double c = 0.0, s = 0.0;
      for (double a : psi) {
        const double d = std::remainder(a - centre, 2.0 * kPi);
        if (std::abs(d) > 3.0 * h) continue;
        const double w = std::exp(-0.5 * d * d / (h * h));
        c += w * std::cos(d);
        s += w * std::sin(d);
      }
      const double step = std::atan2(s, c);
      centre += step;
      if (std::abs(step) < 1e-6) break;
    }
  }
  double yaw = 0.25 * centre;
  yaw -= std::floor(yaw / (0.5 * kPi)) * 0.5 * kPi;
  if (yaw >= 0.5 * kPi) yaw -= 0.5 * kPi;
  out.yaw_rad = yaw;
  out.support = static_cast<double>(inside) / static_cast<double>(psi.size());
  return out;
}

}  // namespace opo
