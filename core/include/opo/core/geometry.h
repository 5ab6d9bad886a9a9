// SE(3) / SE(2) / SO(3) helpers. Conventions (docs/design.md "Conventions"): T_a_b maps points in frame b to
// frame a; quaternions are written x y z w; rpy = roll about x, pitch about y, yaw about z
// applied as R = Rz(yaw) * Ry(pitch) * Rx(roll).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "opo/core/status.h"

namespace opo {

constexpr double kPi = 3.14159265358979323846;

Eigen::Matrix3d skew(const Eigen::Vector3d& v);

// Wraps an angle to (-pi, pi].
double wrap_angle(double angle_rad);

Eigen::Matrix3d rotation_from_rpy(double roll_rad, double pitch_rad, double yaw_rad);
// Inverse of rotation_from_rpy (pitch in [-pi/2, pi/2]).
Eigen::Vector3d rpy_from_rotation(const Eigen::Matrix3d& R);

// Unit quaternion from x y z w; fails when the norm is (near) zero or not finite.
Result<Eigen::Quaterniond> quaternion_from_xyzw(double x, double y, double z, double w);

Eigen::Isometry3d make_pose(const Eigen::Vector3d& t, const Eigen::Matrix3d& R);
Eigen::Isometry3d make_pose(const Eigen::Vector3d& t, const Eigen::Quaterniond& q);

// Planar pose (x, y, yaw) lifted to SE(3): rotation about +z, translation in the z = 0 plane.
Eigen::Isometry3d se2_to_se3(double x_m, double y_m, double yaw_rad);

// SO(3) exponential and logarithm (axis-angle vector <-> rotation matrix).
Eigen::Matrix3d so3_exp(const Eigen::Vector3d& omega);
Eigen::Vector3d so3_log(const Eigen::Matrix3d& R);

// Closest rotation matrix (SVD projection); used to accept slightly non-orthonormal input.
Eigen::Matrix3d orthonormalize(const Eigen::Matrix3d& R);
// True when R is orthonormal with det +1 within tol.
bool is_rotation(const Eigen::Matrix3d& R, double tol = 1e-6);

// Angle of the relative rotation between two rotations, radians in [0, pi].
double rotation_angle_between(const Eigen::Matrix3d& Ra, const Eigen::Matrix3d& Rb);

}  // namespace opo
