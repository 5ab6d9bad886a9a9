// Trajectory accuracy (paper Table 3, TUM RGB-D benchmark conventions): absolute trajectory
// error after a rigid Umeyama alignment without scale, and relative pose error over a fixed time
// step, with estimate and ground truth associated by timestamp.
#pragma once

#include <Eigen/Geometry>
#include <utility>
#include <vector>

#include "opo/core/status.h"

namespace opo {

// Index pairs (i into a, j into b) of the nearest timestamps within max_dt_s, one-to-one, in
// time order. Both inputs must be sorted.
std::vector<std::pair<std::size_t, std::size_t>> associate_by_time(const std::vector<double>& a,
                                                                   const std::vector<double>& b, double max_dt_s);

// T minimising sum |T * from_i - to_i|^2 over rotations and translations (Umeyama 1991, no
// scale). Needs >= 3 non-collinear points for a unique rotation.
Eigen::Isometry3d umeyama_rigid(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to);

struct AteResult {
  int pairs = 0;
  double rmse_m = 0, mean_m = 0, median_m = 0, max_m = 0;
  Eigen::Isometry3d alignment = Eigen::Isometry3d::Identity();  // applied to the estimate
};

// Translation ATE of `estimate` against `truth` (T_world_camera each); fewer than 3 associated
// pairs is an error.
Result<AteResult> absolute_trajectory_error(const std::vector<double>& truth_t,
                                            const std::vector<Eigen::Isometry3d>& truth,
                                            const std::vector<double>& estimate_t,
                                            const std::vector<Eigen::Isometry3d>& estimate,
                                            double max_dt_s = 0.02);

struct RpeResult {
  int pairs = 0;
  double trans_rmse_m = 0, rot_rmse_deg = 0;
};

// RPE over delta_s: for each associated pose i and the first pose j with t_j >= t_i + delta_s,
// the error of the estimated relative motion against the true one.
RpeResult relative_pose_error(const std::vector<double>& truth_t, const std::vector<Eigen::Isometry3d>& truth,
                              const std::vector<double>& estimate_t, const std::vector<Eigen::Isometry3d>& estimate,
                              double delta_s = 1.0, double max_dt_s = 0.02);

}  // namespace opo
