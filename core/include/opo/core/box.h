// Gravity-aligned oriented box: centre, yaw about +z, extent (l along the box x axis, w, h).
#pragma once

#include <Eigen/Core>
#include <array>

#include "opo/core/ellipsoid.h"

namespace opo {

struct GravityBox {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
  Eigen::Vector3d extent = Eigen::Vector3d::Ones();  // full side lengths (m)

  Eigen::Matrix3d rotation() const;
  std::array<Eigen::Vector3d, 8> corners() const;
  // Exact signed distance (negative inside) and its gradient (unit length outside).
  double signed_distance(const Eigen::Vector3d& p, Eigen::Vector3d* gradient = nullptr) const;
  // The footprint grown by margin_m holds p's x, y (p taken at the box's height).
  bool footprint_contains(const Eigen::Vector3d& p, double margin_m) const {
    return signed_distance(Eigen::Vector3d(p.x(), p.y(), center.z())) < margin_m;
  }
  // Ellipsoid through the 8 corners (semi-axes = half extents * sqrt(3)): it contains the box,
  // so a camera that sees the whole ellipsoid sees the whole box.
  Ellipsoid circumscribed_ellipsoid() const;
  Status validate() const;
};

}  // namespace opo
