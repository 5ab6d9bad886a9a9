// Per-object evaluation of an estimated object map against ground truth (paper Table 1):
// each true object is matched to at most one estimate of the same label (largest 3-D overlap,
// else the nearest centre within max_match_distance_m); unmatched true objects count as
// missed (IoU 0, no errors).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "opo/core/box.h"

namespace opo {

struct LabelledBox {
  std::string id, label;
  GravityBox box;
  // Truth only: the yaws at which the object's box is as tight as at box.yaw_rad (an object
  // without a well-defined orientation, such as a vase with flowers); the rotation error is
  // measured to the nearest of them.
  std::vector<double> equivalent_yaws_rad = {};
};

struct ObjectScore {
  std::string truth_id, label;
  std::optional<std::string> estimate_id;  // nullopt = missed
  double size_iou = 0.0, iou_3d = 0.0;
  double trans_err_m = 0.0, rot_err_rad = 0.0;  // meaningful when matched
};

struct MapScore {
  std::vector<ObjectScore> objects;
  int missed = 0;
  // Means over every true object for the IoUs (missed = 0), over matched objects for errors.
  double mean_size_iou = 0.0, mean_iou_3d = 0.0, mean_trans_err_m = 0.0, mean_rot_err_rad = 0.0;
};

MapScore evaluate_object_map(const std::vector<LabelledBox>& truth, const std::vector<LabelledBox>& estimates,
                             double max_match_distance_m = 1.0);

}  // namespace opo
