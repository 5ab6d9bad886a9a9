// The floor of a scene: the lowest large near-horizontal plane of a point set, and the rigid
// correction that puts it at z = 0 with gravity along -z (docs/run.md "Frames").
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "opo/core/config.h"
#include "opo/core/plane.h"
#include "opo/core/status.h"

namespace opo {

struct FloorConfig {
  // Candidate planes: normal within this angle of the frame's +z. A level first camera (the
  // tracker's frame without ground truth) can be off by its tilt; walls stay 90° off.
  double max_tilt_deg = 40.0;
  double inlier_distance_m = 0.02;
  int iterations = 400;
  // Score = inliers - below_weight * points more than below_margin_m under the plane: the floor
  // is the plane with (almost) nothing under it, not the largest table top.
  double below_weight = 4.0;
  double below_margin_m = 0.08;
  int min_inliers = 500;
  int max_points = 200000;  // larger inputs are subsampled evenly
  std::uint64_t seed = 1;
  Status validate() const;
};
void read_config(const yaml::Reader& r, FloorConfig* c);
void write_config(ConfigWriter& w, const FloorConfig& c);

struct FloorEstimate {
  Plane plane;           // normal up (+z side), refined by least squares on the inliers
  int inliers = 0;
  int points_below = 0;  // more than below_margin_m under it
  double tilt_deg = 0.0;  // angle between the plane's normal and +z
  double height_m = 0.0;  // the plane's z at the inliers' centroid
};

// RANSAC over `points` (NaN ones skipped). kInfeasible when no candidate has min_inliers points.
Result<FloorEstimate> estimate_floor(const std::vector<Eigen::Vector3d>& points, const FloorConfig& config);

// T_levelled_world: with `rotate`, the smallest rotation taking the floor's normal to +z (about
// normal x z), then the shift that puts the floor at z = 0; without it (a frame already
// gravity-aligned) only the shift of the floor's height.
Eigen::Isometry3d levelling_transform(const FloorEstimate& floor, bool rotate);

}  // namespace opo
