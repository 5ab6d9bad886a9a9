#include "opo/active/active_mapper.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "opo/active/recording_plans.h"
#include "opo/core/config_fields.h"
#include "opo/core/geometry.h"
#include "opo/planning/plan_io.h"

namespace opo {
namespace {

template <class C, class V>
void visit_fields(C& c, V& v) {
  v.choice("method", c.method, {"opo", "orbit"});
  v("look_around_turn_rad", c.look_around_turn_rad, config::non_negative());
  v("look_around_states", c.look_around_states, config::at_least(2));
  v("look_around_min_duration_s", c.look_around_min_duration_s, config::non_negative());
  v("max_targets", c.max_targets, config::non_negative());
  v("explored_margin_m", c.explored_margin_m, config::non_negative());
  v("obstacle_min_height_m", c.obstacle_min_height_m, config::non_negative());
  v("obstacle_voxel_m", c.obstacle_voxel_m, config::in(0.01, 1.0));
  v("workspace_margin_m", c.workspace_margin_m, config::non_negative());
  v("contact_patch_radius_m", c.contact_patch_radius_m, config::in(0.0, 5.0));
  v("cluster_min_observations", c.cluster_min_observations, config::non_negative());
  v("min_observations_for_target", c.min_observations_for_target, config::at_least(1));
  v("replan", c.replan);
  v("replan_check_period_s", c.replan_check_period_s, config::in(0.01, 60.0));
  v("max_replans_per_target", c.max_replans_per_target, config::in(0, 100));
  v("replan_blocking_voxels", c.replan_blocking_voxels, config::in(1, 100000));
  v("replan_growth_m", c.replan_growth_m, config::in(0.01, 10.0));
  v("view_lost_s", c.view_lost_s, config::in(0.1, 600.0));
}

Trajectory trajectory_from_configs(const std::vector<RobotConfig>& configs) {
  Trajectory t;
  for (const RobotConfig& c : configs) t.states.push_back(make_state(c, RobotConfig::Zero()));
  return t;
}

// Points on a disc of radius `radius` across `normal` at `point`, half a voxel behind it (inside
// the obstacle), every half voxel: the voxels a contact there tells the map about.
std::vector<Eigen::Vector3d> contact_patch(const Eigen::Vector3d& point, const Eigen::Vector3d& normal, double radius,
                                           double voxel) {
  const Eigen::Vector3d n = normal.normalized();
  const Eigen::Vector3d a = n.unitOrthogonal(), b = n.cross(a);
  const Eigen::Vector3d c = point - 0.5 * voxel * n;
  const double step = 0.5 * voxel;
  const int k = static_cast<int>(std::floor(radius / step));
  std::vector<Eigen::Vector3d> out;
  for (int i = -k; i <= k; ++i)
    for (int j = -k; j <= k; ++j)
      if (std::hypot(i * step, j * step) <= radius) out.push_back(c + i * step * a + j * step * b);
  return out;
}

// The robot's clearance from the map's occupied space at `c`: the least sphere distance minus
// its radius (negative: inside). +large without a map.
double map_clearance_m(const Kinematics& kin, const RobotConfig& c, const DistanceField* map) {
  double worst = 1e9;
  if (!map || map->empty()) return worst;
  const KinematicState s = kin.compute(c);
  for (std::size_t k = 0; k < s.sphere_centers_world.size(); ++k)
    worst = std::min(worst, map->cell_distance(s.sphere_centers_world[k]) - kin.robot().spheres[k].radius_m);
  return worst;
}

}  // namespace

OPO_CONFIG_IO(ActiveConfig, visit_fields)

ActiveMapper::ActiveMapper(Robot& robot, ObjectSlam& slam, const ActiveConfig& config, const PlannerConfig& planner,
                           const Workspace& workspace, Progress progress, FrameSink sink)
    : robot_(robot), slam_(slam), cfg_(config), planner_(planner), workspace_(workspace),
      progress_(std::move(progress)), sink_(std::move(sink)) {}

ActiveMapper::~ActiveMapper() = default;

struct ActiveMapper::PlanWatch {
  GravityBox box;  // the target box the plan was made for
  int approach_states = 0;
  // Replans left for this target. Without, the watch only stops the plan short of newly mapped
  // occupied space in its way: the robot does not drive into what it has seen.
  bool may_replan = true;
  std::vector<bool> blocked;  // per state: newly mapped occupied space touches its spheres
  // Per state of the plan: the robot's spheres (centres; radii from the model), how far they
  // reach from the chassis centre, and whether the planned camera sees the box's centre.
  std::vector<std::vector<Eigen::Vector3d>> spheres;
  std::vector<Eigen::Vector2d> chassis;
  std::vector<double> reach_m;
  std::vector<bool> sees_center;
  double last_check_s = -1e18;
  double lost_since_s = -1.0;  // the target out of view since then (< 0: in view)
  int blocking_voxels = 0;
  std::optional<GravityBox> grown;  // the target's cluster box, when it outgrew `box`
  std::string reason;               // why the loop stopped the plan (empty: it did not)
};

void ActiveMapper::say(const std::string& line) const {
  if (progress_) progress_(line);
}

Result<ActiveRun> ActiveMapper::run() {
  const auto t0 = std::chrono::steady_clock::now();
  if (Status s = look_around(); !s) return s;
  for (int round = 0; round < cfg_.max_targets; ++round) {
    auto more = observe_next(round);
    if (!more) return more.status();
    if (!*more) break;
  }
  slam_.finalize();
  run_.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return std::move(run_);
}

Status ActiveMapper::look_around() {
  say("look-around at the start pose");
  RobotConfig start;
  start.head<3>() = estimated_chassis();
  start.tail<kNumJoints>() = robot_.joints();
  std::vector<RobotConfig> cs;
  for (int i = 0; i < cfg_.look_around_states; ++i) {
    RobotConfig c = start;
    c[2] += cfg_.look_around_turn_rad * i / std::max(1, cfg_.look_around_states - 1);
    cs.push_back(c);
  }
  auto done = execute(trajectory_from_configs(cs), start.head<3>(), cfg_.look_around_min_duration_s,
                      ActivePhase::kLookAround, -1);
  if (!done) return done.status();
  if (!done->contact.empty()) say("the look-around stopped: " + done->contact);
  run_.look_around_time_s = done->execution_time_s;
  return Status::ok();
}

const ObjectCluster* ActiveMapper::pick_target(const std::vector<ObjectCluster>& clusters, double* distance_m) const {
  const ObjectCluster* best = nullptr;
  *distance_m = 1e18;
  const Eigen::Vector3d chassis = estimated_chassis();
  for (const auto& c : clusters) {
    if (explored(c.box) || !confirmed(c)) continue;
    const double d = (c.box.center.head<2>() - chassis.head<2>()).norm();
    if (d < *distance_m) {
      *distance_m = d;
      best = &c;
    }
  }
  return best;
}

Result<bool> ActiveMapper::observe_next(int round) {
  const std::vector<ObjectCluster> clusters = slam_.objects().clusters(cfg_.cluster_min_observations);
  double distance_m = 0.0;
  const ObjectCluster* best = pick_target(clusters, &distance_m);
  if (!best) return false;
  ActiveTarget rec;
  rec.cluster_box = best->box;
  {
    std::ostringstream os;
    os << "round " << round + 1 << ": target cluster at (" << best->box.center.x() << ", " << best->box.center.y()
       << "), extent " << best->box.extent.x() << " x " << best->box.extent.y() << " x " << best->box.extent.z()
       << " m, " << distance_m << " m away";
    say(os.str());
  }
  explored_.push_back(best->box);
  GravityBox box = best->box;
  const bool watched_method = cfg_.replan && cfg_.method == PlanMethod::kOpo;
  for (int attempt = 0;; ++attempt) {
    PlanRequest req;
    req.target = ObservationTarget::from_box(box);
    const Eigen::Vector3d start = estimated_chassis();
    req.start_pose = start;
    req.start_joints = robot_.joints();
    req.map = distance_field();
    auto plan = plan_observation(robot_.kinematics(), req, planner_, cfg_.method);
    if (!plan) {
      if (attempt == 0) {
        rec.status = plan.status().message();
        say("  planning failed: " + rec.status + "; the cluster is skipped");
      } else {
        say("  replanning failed: " + plan.status().message() + "; the target is left as it is");
      }
      break;
    }
    rec.planned = true;
    rec.status = "ok";
    rec.cluster_box = box;
    rec.planning_time_s += plan->planning_time_s;
    rec.plan_complete = plan->complete;
    rec.incomplete_reason = plan->incomplete_reason;
    rec.plan_infeasible = !plan->complete && plan->feasibility.infeasible();
    if (!plan->complete) say("  " + plan->incomplete_reason);
    {
      const Kinematics& kin = *robot_.kinematics();
      const TimedTrajectory timing = time_parameterize(kin, plan->trajectory);
      const PlanMetrics metrics = evaluate_plan(kin, plan->trajectory, timing, req.target, req.map.get(),
                                                plan->planning_time_s);
      rec.plans_json.push_back(plan_to_json(kin, *plan, req.target, timing, metrics,
                                            evaluate_plan_phases(kin, *plan, req.target, req.map.get())));
    }
    if (watched_method) watch(*plan, box, attempt < cfg_.max_replans_per_target);
    auto done = execute(plan->trajectory, start, 0.0, ActivePhase::kObservation, round);
    const std::unique_ptr<PlanWatch> watched = std::move(watch_);
    if (!done) return done.status();
    rec.execution_time_s += done->execution_time_s;
    rec.frames += done->frames;
    rec.chassis_path_length_m += done->chassis_path_length_m;
    std::ostringstream os;
    os << "  " << plan_method_name(cfg_.method) << " plan: " << plan->trajectory.size() << " states, planned in "
       << plan->planning_time_s << " s, executed " << done->execution_time_s << " s (" << done->frames
       << " frames), chassis path " << done->chassis_path_length_m << " m";
    say(os.str());
    if (!done->contact.empty()) {  // a failure of this plan; the loop goes on from where the robot stopped
      rec.contact = done->contact;
      rec.status = "contact: " + done->contact;
      say("  the robot stopped: " + done->contact + " after " + std::to_string(done->execution_time_s) + " s");
      if (done->contact_point && done->contact_normal && cfg_.contact_patch_radius_m > 0) {
        const std::vector<Eigen::Vector3d> patch = contact_patch(*done->contact_point, *done->contact_normal,
                                                                 cfg_.contact_patch_radius_m, cfg_.obstacle_voxel_m);
        slam_.shared_octomap()->mark_occupied(patch);
        const Eigen::Vector3d& cp = *done->contact_point;
        std::ostringstream ms;
        ms << "  the contact is mapped: a " << cfg_.contact_patch_radius_m << " m disc at (" << cp.x() << ", " << cp.y()
           << ", " << cp.z() << ")";
        say(ms.str());
      }
      if (done->contact_config) {
        std::ostringstream cs;
        cs << "  clearance there in the plan's map "
           << map_clearance_m(*robot_.kinematics(), *done->contact_config, req.map.get()) << " m, in the map now "
           << map_clearance_m(*robot_.kinematics(), *done->contact_config, distance_field().get()) << " m";
        say(cs.str());
      }
      break;
    }
    if (!done->stopped || !watched || watched->reason.empty()) break;
    if (!watched->may_replan) {
      rec.status = "stopped: " + watched->reason;
      say("  the plan stopped: " + watched->reason);
      break;
    }
    ++rec.replans;
    rec.replan_reasons.push_back(watched->reason);
    say("  replanning: " + watched->reason);
    if (watched->grown) {
      box = *watched->grown;
      explored_.push_back(box);
    }
  }
  run_.planning_time_s += rec.planning_time_s;
  run_.execution_time_s += rec.execution_time_s;
  run_.chassis_path_length_m += rec.chassis_path_length_m;
  run_.targets.push_back(rec);
  return true;
}

void ActiveMapper::watch(const Plan& plan, const GravityBox& box, bool may_replan) {
  auto w = std::make_unique<PlanWatch>();
  w->box = box;
  w->may_replan = may_replan;
  w->blocked.assign(plan.trajectory.states.size(), false);
  w->approach_states = plan.approach_states;
  const Kinematics& kin = *robot_.kinematics();
  const PinholeCamera& K = robot_.camera();
  for (const StateVector& st : plan.trajectory.states) {
    const KinematicState ks = kin.compute(state_config(st));
    const Eigen::Vector3d chassis(st[0], st[1], 0.0);
    double reach = 0.0;
    for (std::size_t k = 0; k < ks.sphere_centers_world.size(); ++k)
      reach = std::max(reach, (ks.sphere_centers_world[k] - chassis).head<2>().norm() + kin.robot().spheres[k].radius_m);
    w->spheres.push_back(ks.sphere_centers_world);
    w->chassis.push_back(chassis.head<2>());
    w->reach_m.push_back(reach);
    const auto uv = K.project(ks.T_world_camera.inverse() * box.center);
    w->sees_center.push_back(uv && K.in_image(*uv));
  }
  slam_.octomap().track_changes();
  watch_ = std::move(w);
}

std::string ActiveMapper::check_watch(const RobotFrame& frame, const Eigen::Isometry3d& T_world_camera, bool fallback) {
  PlanWatch& w = *watch_;
  const double t = frame.rgbd.timestamp_s;
  const int n = static_cast<int>(w.spheres.size());
  const int here = std::clamp(static_cast<int>(std::lround(frame.trajectory_index)), 0, n - 1);
  std::ostringstream why;
  // No replans left: stop a few states short of the first blocked one.
  constexpr int kStopStatesAhead = 3;
  if (!w.may_replan && w.blocking_voxels >= cfg_.replan_blocking_voxels) {
    for (int i = here + 1; i <= std::min(n - 1, here + kStopStatesAhead); ++i) {
      if (!w.blocked[static_cast<std::size_t>(i)]) continue;
      why << "newly mapped occupied space blocks the plan " << i - here << " states ahead and no replans are left";
      return why.str();
    }
  }
  // The view: every frame the tracker placed, where the plan has the target's centre in view.
  if (w.may_replan && !fallback && here >= w.approach_states && w.sees_center[here]) {
    const PinholeCamera& K = robot_.camera();
    const auto uv = K.project(T_world_camera.inverse() * w.box.center);
    const bool seen = uv && K.in_image(*uv);
    if (seen) {
      w.lost_since_s = -1.0;
    } else if (w.lost_since_s < 0) {
      w.lost_since_s = t;
    } else if (t - w.lost_since_s >= cfg_.view_lost_s) {
      why << "the camera lost the target for " << t - w.lost_since_s << " s";
      return why.str();
    }
  }
  if (t - w.last_check_s < cfg_.replan_check_period_s) return "";
  w.last_check_s = t;
  // Newly mapped occupied space in the way of the rest of the plan (the planner's obstacles:
  // above the floor's speckle), a voxel touching a sphere.
  const double min_z = std::max(planner_.floor_clearance_m, cfg_.obstacle_min_height_m);
  const double half_voxel = 0.5 * cfg_.obstacle_voxel_m;
  const RobotModel& robot = robot_.kinematics()->robot();
  int first_blocked = -1;
  for (const Eigen::Vector3d& v : slam_.octomap().take_newly_occupied()) {
    if (v.z() <= min_z) continue;
    bool counted = false;
    for (int i = here + 1; i < n; ++i) {
      if ((v.head<2>() - w.chassis[i]).norm() > w.reach_m[i] + half_voxel) continue;
      bool hit = false;
      for (std::size_t k = 0; k < w.spheres[i].size() && !hit; ++k) {
        hit = (v - w.spheres[i][k]).norm() < robot.spheres[k].radius_m + half_voxel;
      }
      if (!hit) continue;
      w.blocked[static_cast<std::size_t>(i)] = true;
      if (!counted) {
        counted = true;
        ++w.blocking_voxels;
        if (first_blocked < 0 || i < first_blocked) first_blocked = i;
      }
    }
  }
  if (!w.may_replan) return "";
  if (first_blocked >= 0 && w.blocking_voxels >= cfg_.replan_blocking_voxels) {
    why << "newly mapped occupied space blocks the plan " << first_blocked - here << " states ahead ("
        << w.blocking_voxels << " voxels)";
    return why.str();
  }
  // The target's cluster outgrew the plan's box.
  double worst = 0.0;
  for (const ObjectCluster& c : slam_.objects().clusters(cfg_.cluster_min_observations)) {
    if (!w.box.footprint_contains(c.box.center, 0.0) && !c.box.footprint_contains(w.box.center, 0.0)) continue;
    double out = 0.0;
    for (const Eigen::Vector3d& p : c.box.corners()) out = std::max(out, w.box.signed_distance(p));
    if (out > std::max(worst, cfg_.replan_growth_m)) {
      worst = out;
      w.grown = c.box;
    }
  }
  if (w.grown) {
    why << "the target's cluster outgrew the plan's box by " << worst << " m";
    return why.str();
  }
  return "";
}

Eigen::Vector3d ActiveMapper::estimated_chassis() const {
  const Eigen::Vector3d reported = robot_.chassis_pose();
  if (robot_.localised() || slam_.trajectory().empty()) return reported;
  RobotConfig q;
  q.head<3>() = reported;
  q.tail<kNumJoints>() = robot_.joints();
  // Camera to base through the arm's encoders; the base follows from the SLAM's camera pose.
  const Eigen::Isometry3d T_wb_reported = se2_to_se3(reported.x(), reported.y(), reported.z());
  const Eigen::Isometry3d T_bc = T_wb_reported.inverse() * robot_.kinematics()->camera_pose(q);
  const Eigen::Isometry3d T_wb = slam_.trajectory().back() * T_bc.inverse();
  const double yaw = std::atan2(T_wb.linear()(1, 0), T_wb.linear()(0, 0));
  return Eigen::Vector3d(T_wb.translation().x(), T_wb.translation().y(), reported.z() + wrap_angle(yaw - reported.z()));
}

bool ActiveMapper::confirmed(const ObjectCluster& c) const {
  return cluster_confirmed(slam_.objects(), c, cfg_.min_observations_for_target);
}

bool ActiveMapper::explored(const GravityBox& box) const {
  for (const GravityBox& e : explored_)
    if (e.footprint_contains(box.center, cfg_.explored_margin_m) || box.footprint_contains(e.center, 0.0)) return true;
  return false;
}

std::shared_ptr<const DistanceField> ActiveMapper::distance_field() const {
  return obstacle_field(slam_.octomap(), cfg_, planner_, workspace_);
}

Result<Execution> ActiveMapper::execute(const Trajectory& traj, const Eigen::Vector3d& planned_from,
                                        double min_duration_s, ActivePhase phase, int round) {
  return robot_.execute(traj, planned_from, min_duration_s,
                        [&](RobotFrame& f) { return on_frame(f, phase, round); });
}

Result<FrameReply> ActiveMapper::on_frame(RobotFrame& frame, ActivePhase phase, int round) {
  const SlamStep step = slam_.process(frame.rgbd, robot_.camera(), frame.T_world_camera_odom);
  ActiveFrame rec;
  rec.t_s = frame.rgbd.timestamp_s;
  rec.phase = phase;
  rec.round = round;
  rec.T_world_camera = step.T_world_camera;
  rec.T_world_camera_odom = frame.T_world_camera_odom;
  rec.fallback = step.status == SlamFrameStatus::kFallback;
  if (step.tracking) {
    rec.tracking_status = track_status_name(step.tracking->status);
    rec.tracking_failure = step.tracking->failure;
    rec.tracking_failure_kind = track_failure_name(step.tracking->failure_kind);
    rec.tracking_valid_points = step.tracking->valid_points;
  }
  if (rec.fallback && slam_.counters().fallbacks <= 5)
    say("  tracking fell back at t = " + std::to_string(rec.t_s) + " s: " + rec.tracking_failure);
  if (sink_) {
    if (Status s = sink_(frame.rgbd, rec); !s) return s;
  }
  run_.frames.push_back(rec);
  if (run_.frames.size() % 100 == 0) {
    std::ostringstream os;
    os << "  frame " << run_.frames.size() << " (t = " << rec.t_s << " s), " << slam_.objects().objects().size()
       << " map objects";
    say(os.str());
  }
  if (watch_ && watch_->reason.empty()) {
    watch_->reason = check_watch(frame, step.T_world_camera, rec.fallback);
    if (!watch_->reason.empty()) return FrameReply::kStop;
  }
  return FrameReply::kContinue;
}

}  // namespace opo
