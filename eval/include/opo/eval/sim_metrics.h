// Metrics of a simulator run (paper Tables 1-3): object accuracy against the scene's truth,
// path, motion time, self-observation and complete views, collisions, and the mapping poses'
// ATE / RPE against the true camera trajectory.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "opo/core/json.h"
#include "opo/eval/object_eval.h"
#include "opo/sim/closed_loop.h"
#include "opo/sim/scene.h"

namespace opo {

// Why a tracking fallback happened, from the tracker's failed test and the frame's sensor counts
// (docs/evaluation.md, "Tracking fallbacks by cause"):
//   out_of_range       too few valid points, most lost to the sensor's range (the camera against
//                      or inside furniture, or facing only what lies beyond its range)
//   blur               too few valid points lost mostly to motion blur, or too few inliers with
//                      most valid points blurred
//   robot_in_view      the robot's own pixels are at least half of the valid ones
//   few_points         too few valid points otherwise (grazing surfaces, nothing in view)
//   low_overlap        too few ICP inliers (no overlap with the model, or gates too tight)
//   low_overlap_after_loss  the same, on the frame after a fallback (the tracker not recovering)
//   contradicts_map    the frame puts points in the model's free space
//   prediction_jump    the ICP moved too far from the prediction
//   degenerate         degenerate geometry without an odometry prior
//   other              a fallback without a recorded test
enum class FallbackCause {
  kOutOfRange, kBlur, kRobotInView, kFewPoints, kLowOverlap, kLowOverlapAfterLoss, kContradictsMap,
  kPredictionJump, kDegenerate, kOther
};
constexpr int kNumFallbackCauses = 10;
const char* fallback_cause_name(FallbackCause c);
FallbackCause classify_fallback(const SimFrameRecord& frame, bool previous_fell_back);

struct SimMetrics {
  std::string scene, method, fidelity = "full";
  MapScore score;
  double chassis_path_length_m = 0, planning_time_s = 0, execution_time_s = 0, look_around_time_s = 0;
  double self_observation_frame_rate = 0, complete_view_frame_rate = 0;
  int observation_frames = 0, frames = 0;
  int self_observation_frames = 0;  // observation frames with robot pixels in the image
  int collision_frames = 0;  // chassis footprint inside a true object box
  // Plans the robot stopped short of their end because it met a wall or an object (sim.physics).
  int contacts = 0;
  int planned = 0, plans_complete = 0;  // observation plans made, and those the planner found complete
  int plans_infeasible = 0;             // incomplete with an infeasibility the planner found
  int replans = 0;                      // plans stopped and made again (ActiveConfig::replan)
  int floor_contact_frames = 0;  // an arm sphere or the camera through the floor
  bool true_poses = true;
  // Odometry-only camera trajectory against the truth (what tracking has to improve on).
  double odometry_ate_rmse_m = 0, odometry_rpe_1s_trans_m = 0;
  // The mapping poses (the tracker's, or the truth) against the truth: paper Table 3.
  double ate_rmse_m = 0, ate_mean_m = 0, ate_median_m = 0, ate_max_m = 0, rpe_1s_trans_m = 0, rpe_1s_rot_deg = 0;
  int tracking_fallbacks = 0, tracking_odometry_only = 0, tracking_structural_yaw = 0, tracking_wall_position = 0;
  std::array<int, kNumFallbackCauses> fallback_causes{};  // fallback frames by FallbackCause
};

std::vector<LabelledBox> truth_boxes(const Scene& scene);
std::vector<LabelledBox> estimated_boxes(const ObjectMap& objects);
SimMetrics compute_sim_metrics(const Scene& scene, const SimRun& run);
json::Json sim_metrics_json(const SimMetrics& m, const SimRun& run);

// One line per frame (header first): time, phase, round, the tracker's verdict and valid points,
// the sensor model's pixel counts, robot pixels, image motion, target completeness, and the
// mapping pose's and the odometry's translation errors against the truth, a fallback's cause
// (fallback_cause_name). The failure reason is
// the last column (free text without commas).
std::string sim_frames_csv(const SimRun& run);

}  // namespace opo
