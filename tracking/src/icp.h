// Internal to tracking/: frame-to-model registration - point-to-plane ICP with the photometric
// term, coarse to fine, with the odometry prior, degeneracy-aware (docs/tracking.md).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "frame_points.h"
#include "surfel_model.h"

namespace opo::tracking {

struct IcpOutcome {
  Eigen::Isometry3d T;
  int inliers = 0, valid = 0, iterations = 0;
  double rmse = 0, min_eig = 0, wsum = 0;
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
};
// Registers the frame's points `src` against the model rendered at T_ref, from T0. With a prior
// (the odometry's prediction) the update is regularised towards it; with
// manhattan_offset_at_ref the structural yaw pulls the yaw with manhattan_sigma_rad.
IcpOutcome icp(const TrackerConfig& cfg, const std::vector<SourcePoint>& src, const Reference& ref,
               const Eigen::Isometry3d& T_ref, const Eigen::Isometry3d& T0, const GreyImage& grey, const PinholeCamera& K,
               const DepthImage& frame_depth, const Eigen::Isometry3d* prior, const double* manhattan_offset_at_ref,
               double manhattan_sigma_rad);

}  // namespace opo::tracking
