#include "opo/eval/box_metrics.h"

#include <algorithm>
#include <cmath>

#include "opo/core/geometry.h"

namespace opo {
namespace {

double polygon_area(const std::vector<Eigen::Vector2d>& p) {
  double a = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& u = p[i];
    const auto& v = p[(i + 1) % p.size()];
    a += u.x() * v.y() - v.x() * u.y();
  }
  return 0.5 * a;
}

std::vector<Eigen::Vector2d> footprint(const GravityBox& b) {
  const double c = std::cos(b.yaw_rad), s = std::sin(b.yaw_rad);
  const Eigen::Vector2d ex(c, s), ey(-s, c), m = b.center.head<2>();
  const double hx = 0.5 * b.extent.x(), hy = 0.5 * b.extent.y();
  return {m - hx * ex - hy * ey, m + hx * ex - hy * ey, m + hx * ex + hy * ey, m - hx * ex + hy * ey};
}

}  // namespace

double convex_intersection_area(const std::vector<Eigen::Vector2d>& subject, const std::vector<Eigen::Vector2d>& clip) {
  // Sutherland-Hodgman: clip the subject by each edge of the (counter-clockwise) clip polygon.
  std::vector<Eigen::Vector2d> out = subject;
  for (std::size_t e = 0; e < clip.size() && !out.empty(); ++e) {
    const Eigen::Vector2d a = clip[e], b = clip[(e + 1) % clip.size()];
    auto side = [&](const Eigen::Vector2d& p) { return (b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x()); };
    std::vector<Eigen::Vector2d> in = out;
    out.clear();
    for (std::size_t i = 0; i < in.size(); ++i) {
      const Eigen::Vector2d p = in[i], q = in[(i + 1) % in.size()];
      const double sp = side(p), sq = side(q);
      if (sp >= 0) out.push_back(p);
      if ((sp >= 0) != (sq >= 0)) out.push_back(p + (q - p) * (sp / (sp - sq)));
    }
  }
  return out.size() < 3 ? 0.0 : std::max(0.0, polygon_area(out));
}

double iou_3d(const GravityBox& a, const GravityBox& b) {
  const double za0 = a.center.z() - 0.5 * a.extent.z(), za1 = a.center.z() + 0.5 * a.extent.z();
  const double zb0 = b.center.z() - 0.5 * b.extent.z(), zb1 = b.center.z() + 0.5 * b.extent.z();
  const double dz = std::min(za1, zb1) - std::max(za0, zb0);
  if (dz <= 0) return 0.0;
  const double inter = convex_intersection_area(footprint(a), footprint(b)) * dz;
  const double va = a.extent.prod(), vb = b.extent.prod();
  return inter <= 0 ? 0.0 : inter / (va + vb - inter);
}

GravityBox equivalent_box_nearest(const GravityBox& e, const GravityBox& t) {
  auto yaw_gap = [&](double yaw) {
    const double d = std::fmod(std::abs(yaw - t.yaw_rad), kPi);
    return std::min(d, kPi - d);
  };
  GravityBox turned = e;
  turned.yaw_rad = e.yaw_rad + kPi / 2;
  turned.extent = Eigen::Vector3d(e.extent.y(), e.extent.x(), e.extent.z());
  return yaw_gap(turned.yaw_rad) < yaw_gap(e.yaw_rad) ? turned : e;
}

double size_iou(const GravityBox& estimate, const GravityBox& t) {
  const GravityBox e = equivalent_box_nearest(estimate, t);
  const double inter = e.extent.cwiseMin(t.extent).prod();
  return inter / (e.extent.prod() + t.extent.prod() - inter);
}

double translation_error_m(const GravityBox& e, const GravityBox& t) { return (e.center - t.center).norm(); }

double rotation_error_rad(const GravityBox& estimate, const GravityBox& t) {
  const GravityBox e = equivalent_box_nearest(estimate, t);
  const bool square = std::abs(t.extent.x() - t.extent.y()) < 0.1 * std::max(t.extent.x(), t.extent.y());
  const double period = square ? kPi / 2 : kPi;
  double d = std::fmod(std::abs(e.yaw_rad - t.yaw_rad), period);
  return std::min(d, period - d);
}

}  // namespace opo
