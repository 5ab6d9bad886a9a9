#include "opo/eval/object_eval.h"

#include <algorithm>

#include "opo/eval/box_metrics.h"

namespace opo {

MapScore evaluate_object_map(const std::vector<LabelledBox>& truth, const std::vector<LabelledBox>& est,
                             double max_match_distance_m) {
  MapScore m;
  std::vector<bool> used(est.size(), false);
  // Greedy over all same-label pairs: largest overlap first, then nearest centre.
  struct Pair {
    std::size_t t, e;
    double iou, dist;
  };
  std::vector<Pair> pairs;
  for (std::size_t t = 0; t < truth.size(); ++t)
    for (std::size_t e = 0; e < est.size(); ++e) {
      if (truth[t].label != est[e].label) continue;
      const double d = translation_error_m(est[e].box, truth[t].box);
      const double iou = iou_3d(est[e].box, truth[t].box);
      if (iou > 0 || d <= max_match_distance_m) pairs.push_back({t, e, iou, d});
    }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    return a.iou != b.iou ? a.iou > b.iou : a.dist < b.dist;
  });
  std::vector<int> match(truth.size(), -1);
  for (const Pair& p : pairs) {
    if (match[p.t] >= 0 || used[p.e]) continue;
    match[p.t] = static_cast<int>(p.e);
    used[p.e] = true;
  }
  int matched = 0;
  for (std::size_t t = 0; t < truth.size(); ++t) {
    ObjectScore s;
    s.truth_id = truth[t].id;
    s.label = truth[t].label;
    if (match[t] >= 0) {
      const LabelledBox& e = est[static_cast<std::size_t>(match[t])];
      s.estimate_id = e.id;
      s.size_iou = size_iou(e.box, truth[t].box);
      s.iou_3d = iou_3d(e.box, truth[t].box);
      s.trans_err_m = translation_error_m(e.box, truth[t].box);
      s.rot_err_rad = rotation_error_rad(e.box, truth[t].box);
      for (double yaw : truth[t].equivalent_yaws_rad) {
        GravityBox alt = truth[t].box;
        alt.yaw_rad = yaw;
        s.rot_err_rad = std::min(s.rot_err_rad, rotation_error_rad(e.box, alt));
      }
      m.mean_trans_err_m += s.trans_err_m;
      m.mean_rot_err_rad += s.rot_err_rad;
      ++matched;
    } else {
      ++m.missed;
    }
    m.mean_size_iou += s.size_iou;
    m.mean_iou_3d += s.iou_3d;
    m.objects.push_back(s);
  }
  if (!truth.empty()) {
    m.mean_size_iou /= static_cast<double>(truth.size());
    m.mean_iou_3d /= static_cast<double>(truth.size());
  }
  if (matched > 0) {
    m.mean_trans_err_m /= matched;
    m.mean_rot_err_rad /= matched;
  }
  return m;
}

}  // namespace opo
