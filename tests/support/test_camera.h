// Shared test helpers: the Kinect's intrinsics at 640x480 and a look-at camera pose.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "opo/core/camera.h"
#include "opo/core/geometry.h"

namespace opo::test {

// Kinect v1 (TUM's default intrinsics), 640x480.
inline PinholeCamera kinect() {
  PinholeCamera K;
  K.fx = K.fy = 525.0;
  K.cx = 319.5;
  K.cy = 239.5;
  K.width = 640;
  K.height = 480;
  return K;
}

// A camera at `eye` looking at `target` (optical frame: x right, y down, z forward), world z up;
// looking straight up or down, x is the world's x.
inline Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX();
  x.normalize();
  Eigen::Matrix3d R;
  R << x, z.cross(x), z;
  return make_pose(eye, R);
}

}  // namespace opo::test
