#include "opo/core/ellipsoid.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <sstream>

#include "opo/core/geometry.h"

namespace opo {

Eigen::Matrix4d Ellipsoid::dual_quadric() const {
  Eigen::Matrix4d Z = Eigen::Matrix4d::Identity();
  Z.topLeftCorner<3, 3>() = rotation;
  Z.topRightCorner<3, 1>() = center;
  const Eigen::Vector4d d(radii.x() * radii.x(), radii.y() * radii.y(), radii.z() * radii.z(),
                          -1.0);
  return Z * d.asDiagonal() * Z.transpose();
}

Eigen::Matrix4d Ellipsoid::point_quadric() const {
  const Eigen::Vector3d inv_sq = radii.cwiseProduct(radii).cwiseInverse();
  const Eigen::Matrix3d A = rotation * inv_sq.asDiagonal() * rotation.transpose();
  Eigen::Matrix4d Q;
  Q.topLeftCorner<3, 3>() = A;
  Q.topRightCorner<3, 1>() = -A * center;
  Q.bottomLeftCorner<1, 3>() = (-A * center).transpose();
  Q(3, 3) = center.dot(A * center) - 1.0;
  return Q;
}

double Ellipsoid::mahalanobis_sq(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d local = rotation.transpose() * (p - center);
  return local.cwiseQuotient(radii).squaredNorm();
}

Eigen::Vector3d Ellipsoid::surface_point(double az, double el) const {
  const Eigen::Vector3d unit(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                             std::sin(el));
  return center + rotation * unit.cwiseProduct(radii);
}

Status Ellipsoid::validate() const {
  std::ostringstream os;
  if (!center.allFinite() || !radii.allFinite() || !rotation.allFinite()) {
    os << "ellipsoid has non-finite values";
  } else if (!(radii.minCoeff() > 0.0)) {
    os << "ellipsoid radii must be positive, got (" << radii.x() << ", " << radii.y() << ", "
       << radii.z() << ")";
  } else if (!is_rotation(rotation, 1e-6)) {
    os << "ellipsoid rotation is not orthonormal";
  } else {
    return Status::ok();
  }
  return Status::invalid_argument(os.str());
}

Result<Ellipsoid> Ellipsoid::from_dual_quadric(const Eigen::Matrix4d& Q_in) {
  if (!Q_in.allFinite() || std::abs(Q_in(3, 3)) < 1e-15) {
    return Status::invalid_argument("dual quadric is not finite or has Q*44 = 0");
  }
  // Normalise so that Q*44 = -1: then Q* = [M - c cᵀ, -c; -cᵀ, -1].
  const Eigen::Matrix4d Q = -Q_in / Q_in(3, 3);
  Ellipsoid e;
  e.center = -Q.topRightCorner<3, 1>();
  const Eigen::Matrix3d M = Q.topLeftCorner<3, 3>() + e.center * e.center.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(0.5 * (M + M.transpose()));
  if (es.info() != Eigen::Success || !(es.eigenvalues().minCoeff() > 0.0)) {
    return Status::invalid_argument("dual quadric is not an ellipsoid (shape matrix not PD)");
  }
  e.radii = es.eigenvalues().cwiseSqrt();
  e.rotation = es.eigenvectors();
  if (e.rotation.determinant() < 0.0) e.rotation.col(2) *= -1.0;
  return e;
}

Eigen::Matrix<double, 3, 4> projection_matrix(const Eigen::Matrix3d& K,
                                              const Eigen::Isometry3d& T_camera_world) {
  return K * T_camera_world.matrix().topRows<3>();
}

Eigen::Matrix3d project_dual_quadric(const Eigen::Matrix4d& Q_star,
                                     const Eigen::Matrix<double, 3, 4>& P) {
  return P * Q_star * P.transpose();
}

const char* projection_status_name(ProjectionStatus s) {
  switch (s) {
    case ProjectionStatus::kOk: return "ok";
    case ProjectionStatus::kBehind: return "behind";
    case ProjectionStatus::kInside: return "inside";
    case ProjectionStatus::kNotEllipse: return "not_ellipse";
  }
  return "unknown";
}

ProjectedBox conic_bounding_box(const Eigen::Matrix3d& C) {
  ProjectedBox out;
  const double c33 = C(2, 2);
  const double disc_x = C(0, 2) * C(0, 2) - C(0, 0) * c33;
  const double disc_y = C(1, 2) * C(1, 2) - C(1, 1) * c33;
  if (!(c33 < 0.0) || !(disc_x > 0.0) || !(disc_y > 0.0)) {
    out.status = ProjectionStatus::kNotEllipse;
    return out;
  }
  const double sx = std::sqrt(disc_x);
  const double sy = std::sqrt(disc_y);
  // c33 < 0: the '+' root is the minimum.
  out.box.x_min = (C(0, 2) + sx) / c33;
  out.box.x_max = (C(0, 2) - sx) / c33;
  out.box.y_min = (C(1, 2) + sy) / c33;
  out.box.y_max = (C(1, 2) - sy) / c33;
  return out;
}

ProjectedBox project_ellipsoid(const Ellipsoid& e, const PinholeCamera& camera,
                               const Eigen::Isometry3d& T_world_camera) {
  ProjectedBox out;
  const Eigen::Vector3d cam_center = T_world_camera.translation();
  if (e.mahalanobis_sq(cam_center) <= 1.0) {
    out.status = ProjectionStatus::kInside;
    return out;
  }
  const Eigen::Isometry3d T_camera_world = T_world_camera.inverse();
  const Eigen::Vector3d c_cam = T_camera_world * e.center;
  if (!(c_cam.z() > 0.0)) {
    out.status = ProjectionStatus::kBehind;
    return out;
  }
  const Eigen::Matrix3d C =
      project_dual_quadric(e.dual_quadric(), projection_matrix(camera.K(), T_camera_world));
  return conic_bounding_box(C);
}

}  // namespace opo
