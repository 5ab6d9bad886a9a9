#include "opo/core/camera.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace opo {

Eigen::Matrix3d PinholeCamera::K() const {
  Eigen::Matrix3d k;
  k << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return k;
}

std::optional<Eigen::Vector2d> PinholeCamera::project(const Eigen::Vector3d& p,
                                                      double min_depth_m) const {
  if (!(p.z() > min_depth_m)) return std::nullopt;
  return Eigen::Vector2d(fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy);
}

Eigen::Vector3d PinholeCamera::backproject(const Eigen::Vector2d& uv, double z) const {
  return {(uv.x() - cx) / fx * z, (uv.y() - cy) / fy * z, z};
}

bool PinholeCamera::in_image(const Eigen::Vector2d& uv) const {
  return uv.x() >= 0.0 && uv.y() >= 0.0 && uv.x() <= width && uv.y() <= height;
}

double PinholeCamera::horizontal_fov_rad() const { return 2.0 * std::atan(width / (2.0 * fx)); }
double PinholeCamera::vertical_fov_rad() const { return 2.0 * std::atan(height / (2.0 * fy)); }

Status PinholeCamera::validate() const {
  std::ostringstream os;
  if (!(std::isfinite(fx) && std::isfinite(fy) && std::isfinite(cx) && std::isfinite(cy))) {
    os << "intrinsics must be finite numbers";
  } else if (!(fx > 0.0 && fy > 0.0)) {
    os << "focal lengths must be positive, got fx=" << fx << " fy=" << fy;
  } else if (width <= 0 || height <= 0) {
    os << "image size must be positive, got " << width << "x" << height;
  } else {
    return Status::ok();
  }
  return Status::invalid_argument(os.str());
}

ImageBox fov_box(const PinholeCamera& camera, double mx, double my) {
  if (!(mx >= 0.0 && my >= 0.0 && 2.0 * mx < camera.width && 2.0 * my < camera.height)) {
    std::ostringstream os;
    os << "fov_box: margins (" << mx << ", " << my << ") px leave no box in a " << camera.width
       << "x" << camera.height << " image";
    throw std::invalid_argument(os.str());
  }
  return {mx, my, camera.width - mx, camera.height - my};
}

}  // namespace opo
