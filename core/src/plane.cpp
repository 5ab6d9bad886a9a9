#include "opo/core/plane.h"

#include <stdexcept>

namespace opo {

Plane Plane::from_coefficients(const Eigen::Vector4d& pi) {
  const double n = pi.head<3>().norm();
  if (!(n > 1e-12)) throw std::invalid_argument("Plane::from_coefficients: zero normal");
  return {pi.head<3>() / n, pi[3] / n};
}

Plane plane_from_image_line(const Eigen::Matrix3d& K, const Eigen::Vector3d& line) {
  Eigen::Vector4d pi;
  pi.head<3>() = K.transpose() * line;
  pi[3] = 0.0;
  return Plane::from_coefficients(pi);
}

Plane transform_plane(const Eigen::Isometry3d& T_b_a, const Plane& plane_a) {
  Plane out;
  out.normal = T_b_a.linear() * plane_a.normal;
  out.offset = plane_a.offset - out.normal.dot(T_b_a.translation());
  return out;
}

std::array<Plane, 4> frustum_planes(const PinholeCamera& camera, const ImageBox& box) {
  const Eigen::Matrix3d K = camera.K();
  // Lines written so that l·(u, v, 1) > 0 inside the box.
  return {plane_from_image_line(K, Eigen::Vector3d(1.0, 0.0, -box.x_min)),
          plane_from_image_line(K, Eigen::Vector3d(-1.0, 0.0, box.x_max)),
          plane_from_image_line(K, Eigen::Vector3d(0.0, 1.0, -box.y_min)),
          plane_from_image_line(K, Eigen::Vector3d(0.0, -1.0, box.y_max))};
}

Plane bottom_fov_plane(const PinholeCamera& camera, double y_px) {
  return plane_from_image_line(camera.K(), Eigen::Vector3d(0.0, -1.0, y_px));
}

}  // namespace opo
