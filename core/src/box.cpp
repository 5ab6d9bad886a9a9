#include "opo/core/box.h"

#include <cmath>
#include <sstream>

namespace opo {

Eigen::Matrix3d GravityBox::rotation() const {
  return Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

std::array<Eigen::Vector3d, 8> GravityBox::corners() const {
  std::array<Eigen::Vector3d, 8> c;
  const Eigen::Matrix3d R = rotation();
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d s((i & 1) ? 0.5 : -0.5, (i & 2) ? 0.5 : -0.5, (i & 4) ? 0.5 : -0.5);
    c[i] = center + R * s.cwiseProduct(extent);
  }
  return c;
}

double GravityBox::signed_distance(const Eigen::Vector3d& p, Eigen::Vector3d* gradient) const {
  // Rotation about +z by yaw, applied by hand (this runs per sphere in every planner evaluation).
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  const Eigen::Vector3d d = p - center;
  const Eigen::Vector3d local(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
  const Eigen::Vector3d q = local.cwiseAbs() - 0.5 * extent;
  const Eigen::Vector3d outside = q.cwiseMax(0.0);
  const double out_norm = outside.norm();
  const double inside = std::min(q.maxCoeff(), 0.0);
  if (gradient) {
    Eigen::Vector3d g_local = Eigen::Vector3d::Zero();
    if (out_norm > 0.0) {
      g_local = outside / out_norm;
    } else {
      int axis = 0;
      q.maxCoeff(&axis);
      g_local[axis] = 1.0;
    }
    for (int i = 0; i < 3; ++i) g_local[i] *= (local[i] < 0.0 ? -1.0 : 1.0);
    *gradient = Eigen::Vector3d(c * g_local.x() - s * g_local.y(), s * g_local.x() + c * g_local.y(), g_local.z());
  }
  return out_norm + inside;
}

Ellipsoid GravityBox::circumscribed_ellipsoid() const {
  Ellipsoid e;
  e.center = center;
  e.rotation = rotation();
  e.radii = 0.5 * std::sqrt(3.0) * extent;
  return e;
}

Status GravityBox::validate() const {
  if (!center.allFinite() || !extent.allFinite() || !std::isfinite(yaw_rad)) {
    return Status::invalid_argument("object box has non-finite values");
  }
  if (!(extent.minCoeff() > 0.0)) {
    std::ostringstream os;
    os << "object extent must be positive, got (" << extent.x() << ", " << extent.y() << ", "
       << extent.z() << ")";
    return Status::invalid_argument(os.str());
  }
  return Status::ok();
}

}  // namespace opo
