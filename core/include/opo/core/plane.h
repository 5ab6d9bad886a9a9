// Planes n·x + d = 0 with |n| = 1; signed distance positive on the side the normal points to.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

#include "opo/core/camera.h"

namespace opo {

struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0.0;  // d in n·x + d = 0

  double signed_distance(const Eigen::Vector3d& p) const { return normal.dot(p) + offset; }
  Eigen::Vector4d as_vector() const { return {normal.x(), normal.y(), normal.z(), offset}; }
  // From homogeneous coefficients (a, b, c, d); throws std::invalid_argument if (a, b, c) ~ 0.
  static Plane from_coefficients(const Eigen::Vector4d& pi);
};

// The plane through the optical centre that back-projects the image line l (l·(u, v, 1) = 0):
// π = Kᵀ l, expressed in the camera frame. Its normal points to the side where l·x > 0.
Plane plane_from_image_line(const Eigen::Matrix3d& K, const Eigen::Vector3d& line);

// Re-expresses a plane given in frame a in frame b: plane_b = T_b_a * plane_a.
Plane transform_plane(const Eigen::Isometry3d& T_b_a, const Plane& plane_a);

enum class FrustumSide { kLeft = 0, kRight = 1, kTop = 2, kBottom = 3 };

// The four side planes of the frustum through the given image box (camera frame), each with
// the normal pointing into the frustum (signed distance positive inside).
std::array<Plane, 4> frustum_planes(const PinholeCamera& camera, const ImageBox& box);

// The bottom FOV plane (paper eq. 21) for image row v = y_px, normal into the frustum.
Plane bottom_fov_plane(const PinholeCamera& camera, double y_px);

}  // namespace opo
