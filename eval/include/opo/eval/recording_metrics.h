// The tracking of a mapped recording against its ground truth: tracking.json of `opo map`.
#pragma once

#include <string>
#include <vector>

#include "opo/core/json.h"
#include "opo/datasets/tum.h"
#include "opo/slam/recording.h"

namespace opo {

// {"frames", "fallback_frames", "tracking_ms_per_frame", "per_frame": [{"t", "status",
// "inlier_fraction", "rmse_m", "valid_points", "min_eigenvalue", "failure"?}], and with
// groundtruth.txt "ate_rmse_m", "ate_mean_m", "ate_median_m", "ate_max_m", "ate_pairs",
// "rpe_1s_trans_rmse_m", "rpe_1s_rot_rmse_deg"}. Why there is no ATE, when there is ground
// truth but none could be computed, goes to *warning.
json::Json recording_tracking_json(const TumDataset& dataset, const RecordingRun& run, std::string* warning);

}  // namespace opo
