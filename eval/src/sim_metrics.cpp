#include "opo/eval/sim_metrics.h"

#include <algorithm>
#include <iomanip>
#include <sstream>

#include "opo/eval/trajectory_metrics.h"

namespace opo {
namespace {
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;
}  // namespace

const char* fallback_cause_name(FallbackCause c) {
  switch (c) {
    case FallbackCause::kOutOfRange: return "out_of_range";
    case FallbackCause::kBlur: return "blur";
    case FallbackCause::kRobotInView: return "robot_in_view";
    case FallbackCause::kFewPoints: return "few_points";
    case FallbackCause::kLowOverlap: return "low_overlap";
    case FallbackCause::kLowOverlapAfterLoss: return "low_overlap_after_loss";
    case FallbackCause::kContradictsMap: return "contradicts_map";
    case FallbackCause::kPredictionJump: return "prediction_jump";
    case FallbackCause::kDegenerate: return "degenerate";
    case FallbackCause::kOther: return "other";
  }
  return "?";
}

FallbackCause classify_fallback(const SimFrameRecord& f, bool previous_fell_back) {
  const SensorStats& s = f.sensor;
  if (s.robot_pixels > 0 && 2 * s.robot_pixels >= s.valid) return FallbackCause::kRobotInView;
  const std::string& kind = f.tracking_failure_kind;
  if (kind == "too_few_points") {
    if (s.out_of_range >= s.blurred_invalid && s.out_of_range >= s.grazing && s.out_of_range > 0) return FallbackCause::kOutOfRange;
    if (s.blurred_invalid >= s.grazing && s.blurred_invalid > 0) return FallbackCause::kBlur;
    return FallbackCause::kFewPoints;
  }
  if (kind == "low_inlier_fraction") {
    if (2 * (s.blurred_noisy + s.blurred_invalid) >= s.valid + s.blurred_invalid && s.blurred_noisy + s.blurred_invalid > 0)
      return FallbackCause::kBlur;
    return previous_fell_back ? FallbackCause::kLowOverlapAfterLoss : FallbackCause::kLowOverlap;
  }
  if (kind == "contradicts_map") return FallbackCause::kContradictsMap;
  if (kind == "jump") return FallbackCause::kPredictionJump;
  if (kind == "degenerate") return FallbackCause::kDegenerate;
  return FallbackCause::kOther;
}

std::string sim_frames_csv(const SimRun& run) {
  std::ostringstream os;
  os << "t_s,phase,round,tracking,tracker_valid_points,sensor_valid,out_of_range,grazing,blurred_invalid,"
        "blurred_noisy,robot_pixels,max_image_motion_px,target_complete,pose_err_m,odometry_err_m,fallback_cause,failure\n";
  os << std::fixed;
  bool previous_fell_back = false;
  for (const SimFrameRecord& f : run.frames) {
    const std::string cause = f.tracking_fallback ? fallback_cause_name(classify_fallback(f, previous_fell_back)) : "";
    previous_fell_back = f.tracking_fallback;
    std::string why = f.tracking_failure;
    for (char& c : why)
      if (c == ',' || c == '\n') c = ';';
    const double e_used = (f.T_world_camera_used.translation() - f.T_world_camera_true.translation()).norm();
    const double e_odom = (f.T_world_camera_odom.translation() - f.T_world_camera_true.translation()).norm();
    os << std::setprecision(2) << f.t_s << "," << (f.phase == SimPhase::kLookAround ? "look_around" : "observation")
       << "," << f.target_index + 1 << "," << f.tracking_status << "," << f.tracking_valid_points << ","
       << f.sensor.valid << "," << f.sensor.out_of_range << "," << f.sensor.grazing << "," << f.sensor.blurred_invalid
       << "," << f.sensor.blurred_noisy << "," << f.sensor.robot_pixels << "," << std::setprecision(1)
       << f.sensor.max_image_motion_px << "," << (f.target_complete ? 1 : 0) << "," << std::setprecision(4) << e_used << ","
       << e_odom << "," << cause << "," << why << "\n";
  }
  return os.str();
}

std::vector<LabelledBox> truth_boxes(const Scene& scene) {
  std::vector<LabelledBox> out;
  for (const auto& o : scene.objects) out.push_back({o.id, o.label, o.truth, o.truth_equivalent_yaws_rad});
  return out;
}

std::vector<LabelledBox> estimated_boxes(const ObjectMap& objects) {
  std::vector<LabelledBox> out;
  for (const auto& o : objects.objects()) out.push_back({std::to_string(o.id), o.label, o.box});
  return out;
}

SimMetrics compute_sim_metrics(const Scene& scene, const SimRun& run) {
  SimMetrics m;
  m.scene = run.scene;
  m.method = run.method;
  m.fidelity = run.fidelity;
  m.score = evaluate_object_map(truth_boxes(scene), estimated_boxes(*run.objects));
  m.chassis_path_length_m = run.chassis_path_length_m;
  m.planning_time_s = run.planning_time_s;
  m.execution_time_s = run.execution_time_s;
  m.look_around_time_s = run.look_around_time_s;
  m.true_poses = run.true_poses;
  m.frames = static_cast<int>(run.frames.size());
  for (const auto& t : run.targets) {
    m.contacts += !t.contact.empty();
    m.planned += t.planned;
    m.plans_complete += t.planned && t.plan_complete;
    m.plans_infeasible += t.planned && t.plan_infeasible;
    m.replans += t.replans;
  }
  int self = 0, complete = 0;
  for (const auto& f : run.frames) {
    m.collision_frames += f.collision;
    m.floor_contact_frames += f.floor_contact;
    if (f.phase != SimPhase::kObservation) continue;
    ++m.observation_frames;
    self += f.sensor.robot_pixels > 0;
    complete += f.target_complete;
  }
  const SimTrajectories tr = sim_trajectories(run);
  if (auto ate = absolute_trajectory_error(tr.t_s, tr.truth, tr.t_s, tr.odometry)) m.odometry_ate_rmse_m = ate->rmse_m;
  m.odometry_rpe_1s_trans_m = relative_pose_error(tr.t_s, tr.truth, tr.t_s, tr.odometry, 1.0).trans_rmse_m;
  if (auto ate = absolute_trajectory_error(tr.t_s, tr.truth, tr.t_s, tr.used)) {
    m.ate_rmse_m = ate->rmse_m;
    m.ate_mean_m = ate->mean_m;
    m.ate_median_m = ate->median_m;
    m.ate_max_m = ate->max_m;
  }
  const RpeResult rpe = relative_pose_error(tr.t_s, tr.truth, tr.t_s, tr.used, 1.0);
  m.rpe_1s_trans_m = rpe.trans_rmse_m;
  m.rpe_1s_rot_deg = rpe.rot_rmse_deg;
  m.tracking_fallbacks = run.tracking_fallbacks;
  bool previous_fell_back = false;
  for (const SimFrameRecord& f : run.frames) {
    if (f.tracking_fallback) ++m.fallback_causes[static_cast<std::size_t>(classify_fallback(f, previous_fell_back))];
    previous_fell_back = f.tracking_fallback;
  }
  m.tracking_odometry_only = run.tracking_odometry_only;
  m.tracking_structural_yaw = run.tracking_structural_yaw;
  m.tracking_wall_position = run.tracking_wall_position;
  m.self_observation_frames = self;
  if (m.observation_frames > 0) {
    m.self_observation_frame_rate = double(self) / m.observation_frames;
    m.complete_view_frame_rate = double(complete) / m.observation_frames;
  }
  return m;
}

json::Json sim_metrics_json(const SimMetrics& m, const SimRun& run) {
  json::Json j;
  j["scene"] = m.scene;
  j["method"] = m.method;
  j["fidelity"] = m.fidelity;
  j["objects"] = json::Json::array();
  for (const auto& o : m.score.objects) {
    json::Json e = {{"id", o.truth_id}, {"label", o.label}, {"size_iou", o.size_iou}, {"iou_3d", o.iou_3d}};
    if (o.estimate_id) {
      e["estimate_id"] = *o.estimate_id;
      e["trans_err_m"] = o.trans_err_m;
      e["rot_err_deg"] = o.rot_err_rad * kRadToDeg;
    } else {
      e["estimate_id"] = nullptr;
      e["trans_err_m"] = nullptr;
      e["rot_err_deg"] = nullptr;
    }
    j["objects"].push_back(e);
  }
  j["objects_missed"] = m.score.missed;
  j["mean_size_iou"] = m.score.mean_size_iou;
  j["mean_iou_3d"] = m.score.mean_iou_3d;
  j["mean_trans_err_m"] = m.score.mean_trans_err_m;
  j["mean_rot_err_deg"] = m.score.mean_rot_err_rad * kRadToDeg;
  j["chassis_path_length_m"] = m.chassis_path_length_m;
  j["planning_time_s"] = m.planning_time_s;
  j["execution_time_s"] = m.execution_time_s;
  j["motion_time_s"] = m.planning_time_s + m.execution_time_s;  // paper Table 2: planning + execution
  j["look_around_time_s"] = m.look_around_time_s;
  j["self_observation_frames"] = m.self_observation_frames;
  j["self_observation_frame_rate"] = m.self_observation_frame_rate;
  j["complete_view_frame_rate"] = m.complete_view_frame_rate;
  j["frames"] = m.frames;
  j["observation_frames"] = m.observation_frames;
  j["collision_frames"] = m.collision_frames;
  j["contacts"] = m.contacts;
  j["plans"] = m.planned;
  j["plans_complete"] = m.plans_complete;  // by the plan's own verdict (Plan::complete)
  j["plans_infeasible"] = m.plans_infeasible;  // incomplete, with the infeasibility found
  j["replans"] = m.replans;
  j["floor_contact_frames"] = m.floor_contact_frames;
  j["poses"] = m.true_poses ? "true" : "estimated";
  j["ate_rmse_m"] = m.ate_rmse_m;
  j["ate_mean_m"] = m.ate_mean_m;
  j["ate_median_m"] = m.ate_median_m;
  j["ate_max_m"] = m.ate_max_m;
  j["rpe_1s_trans_m"] = m.rpe_1s_trans_m;
  j["rpe_1s_rot_deg"] = m.rpe_1s_rot_deg;
  j["tracking_fallback_frames"] = m.tracking_fallbacks;
  j["tracking_fallback_causes"] = json::Json::object();
  for (int k = 0; k < kNumFallbackCauses; ++k)
    j["tracking_fallback_causes"][fallback_cause_name(static_cast<FallbackCause>(k))] = m.fallback_causes[static_cast<std::size_t>(k)];
  j["tracking_odometry_only_frames"] = m.tracking_odometry_only;
  j["tracking_structural_yaw_frames"] = m.tracking_structural_yaw;
  j["tracking_wall_position_frames"] = m.tracking_wall_position;
  j["odometry_ate_rmse_m"] = m.odometry_ate_rmse_m;
  j["odometry_rpe_1s_trans_m"] = m.odometry_rpe_1s_trans_m;
  j["targets"] = json::Json::array();
  for (const auto& t : run.targets) {
    json::Json ids = json::Json::array();
    for (const auto& id : t.truth_ids) ids.push_back(id);
    json::Json reasons = json::Json::array();
    for (const auto& r : t.replan_reasons) reasons.push_back(r);
    j["targets"].push_back({{"center", json::from_vector(t.cluster_box.center)},
                            {"extent", json::from_vector(t.cluster_box.extent)},
                            {"true_objects", ids},
                            {"status", t.status},
                            {"contact", t.contact},
                            {"plan_complete", t.plan_complete},
                            {"incomplete_reason", t.incomplete_reason},
                            {"plan_infeasible", t.plan_infeasible},
                            {"replans", t.replans},
                            {"replan_reasons", reasons},
                            {"planning_time_s", t.planning_time_s},
                            {"execution_time_s", t.execution_time_s},
                            {"chassis_path_length_m", t.chassis_path_length_m},
                            {"frames", t.frames}});
  }
  j["wall_time_s"] = run.wall_time_s;
  const double n = std::max<std::size_t>(1, run.frames.size());
  j["ms_per_frame"] = {{"render", run.ms_render / n}, {"sensor", run.ms_sensor / n}, {"tracking", run.ms_tracking / n}, {"octomap", run.ms_octomap / n},
                       {"objects", run.ms_objects / n}};
  return j;
}

}  // namespace opo
