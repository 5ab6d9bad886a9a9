// Ellipsoids as dual quadrics and their projection to image boxes (paper §4, docs/design.md "Object completeness factor").
//   Q* = Z diag(a², b², c², −1) Zᵀ,   P = K [I | 0] T_camera_world,   C* = P Q* Pᵀ
//   x = (C*₁₃ ± sqrt(C*₁₃² − C*₁₁ C*₃₃)) / C*₃₃  (likewise y with C*₂₃, C*₂₂)
// With C*₃₃ < 0 (ellipsoid entirely in front of the camera) the '+' root is the minimum.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "opo/core/camera.h"
#include "opo/core/status.h"

namespace opo {

struct Ellipsoid {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // R_world_ellipsoid
  Eigen::Vector3d radii = Eigen::Vector3d::Ones();          // semi-axes a, b, c (metres)

  Eigen::Matrix4d dual_quadric() const;
  // Point quadric Q = (Q*)⁻¹ up to scale: xᵀ Q x < 0 inside, written without inversion.
  Eigen::Matrix4d point_quadric() const;
  // (p − c)ᵀ M⁻¹ (p − c), < 1 inside, = 1 on the surface.
  double mahalanobis_sq(const Eigen::Vector3d& p) const;
  bool contains(const Eigen::Vector3d& p) const { return mahalanobis_sq(p) < 1.0; }
  // Surface point for spherical angles (azimuth, elevation) in the ellipsoid frame.
  Eigen::Vector3d surface_point(double azimuth_rad, double elevation_rad) const;
  // Radii positive and finite, rotation orthonormal.
  Status validate() const;
  // Recovers centre, rotation and radii from a dual quadric (any positive/negative scale).
  static Result<Ellipsoid> from_dual_quadric(const Eigen::Matrix4d& Q_star);
};

// P = K [I | 0] T_camera_world.
Eigen::Matrix<double, 3, 4> projection_matrix(const Eigen::Matrix3d& K,
                                              const Eigen::Isometry3d& T_camera_world);

// C* = P Q* Pᵀ (not normalised: the sign of C*₃₃ carries meaning).
Eigen::Matrix3d project_dual_quadric(const Eigen::Matrix4d& Q_star,
                                     const Eigen::Matrix<double, 3, 4>& P);

enum class ProjectionStatus {
  kOk,          // ellipsoid entirely in front of the camera: the box is exact
  kBehind,      // centre at or behind the camera's principal plane (z <= 0)
  kInside,      // the camera centre is inside the ellipsoid
  kNotEllipse,  // the ellipsoid crosses the principal plane: the outline is not an ellipse
};
const char* projection_status_name(ProjectionStatus s);

struct ProjectedBox {
  ProjectionStatus status = ProjectionStatus::kOk;
  ImageBox box;  // valid only when status == kOk
  bool ok() const { return status == ProjectionStatus::kOk; }
};

// Bounding box of an ellipse from its dual conic. Requires C*₃₃ < 0 and positive
// discriminants; otherwise returns kNotEllipse (this function alone cannot tell behind/inside).
ProjectedBox conic_bounding_box(const Eigen::Matrix3d& C_star);

// Full classification and exact box of the ellipsoid's image outline.
ProjectedBox project_ellipsoid(const Ellipsoid& ellipsoid, const PinholeCamera& camera,
                               const Eigen::Isometry3d& T_world_camera);

}  // namespace opo
