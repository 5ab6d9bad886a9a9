#include "opo/sim/closed_loop.h"

#include <algorithm>
#include <cmath>

#include "opo/core/config_fields.h"

namespace opo {
namespace {

template <class C, class V>
void visit_sim_config(C& c, V& v) {
  v("slam", c.slam);
  v("planner", c.planner);
  v("active", c.active);
  v("sim", c.sim);
  v("run", c.run);
}

// The true objects whose centres lie in the cluster box (grown by the explored margin).
std::vector<std::string> truth_inside(const Scene& scene, const GravityBox& box, double margin) {
  std::vector<std::string> ids;
  for (const auto& o : scene.objects)
    if (box.footprint_contains(o.truth.center, margin)) ids.push_back(o.id);
  return ids;
}

SimFrameRecord frame_record(const ActiveFrame& a, const SimTruthFrame& t) {
  SimFrameRecord r;
  r.t_s = a.t_s;
  r.phase = a.phase;
  r.target_index = a.round;
  r.config_true = t.config;
  r.T_world_camera_true = t.T_world_camera;
  r.T_world_camera_used = a.T_world_camera;
  r.T_world_camera_odom = t.T_world_camera_odom;
  r.tracking_fallback = a.fallback;
  r.tracking_status = a.tracking_status;
  r.tracking_failure = a.tracking_failure;
  r.tracking_failure_kind = a.tracking_failure_kind;
  r.tracking_valid_points = a.tracking_valid_points;
  r.sensor = t.sensor;
  r.collision = t.collision;
  r.floor_contact = t.floor_contact;
  return r;
}

// The truth beside the estimate: target records with the true objects inside, frame records
// with whether the round's true boxes were entirely in view.
SimRun assemble(const Scene& scene, const SimConfig& cfg, const ActiveRun& a, const SimRobot& robot,
                const ObjectSlam& slam) {
  SimRun run;
  run.scene = scene.name;
  run.method = plan_method_name(cfg.active.method);
  run.fidelity = sim_fidelity_name(cfg.sim.fidelity);
  run.true_poses = !cfg.slam.track;
  std::vector<std::vector<GravityBox>> round_truth;
  for (const ActiveTarget& t : a.targets) {
    SimTargetRecord rec;
    rec.cluster_box = t.cluster_box;
    rec.truth_ids = truth_inside(scene, t.cluster_box, cfg.active.explored_margin_m);
    rec.planned = t.planned;
    rec.status = t.status;
    rec.contact = t.contact;
    rec.plan_complete = t.plan_complete;
    rec.incomplete_reason = t.incomplete_reason;
    rec.plan_infeasible = t.plan_infeasible;
    rec.replans = t.replans;
    rec.replan_reasons = t.replan_reasons;
    rec.planning_time_s = t.planning_time_s;
    rec.execution_time_s = t.execution_time_s;
    rec.chassis_path_length_m = t.chassis_path_length_m;
    rec.frames = t.frames;
    rec.plans_json = t.plans_json;
    std::vector<GravityBox> boxes;
    for (const auto& o : scene.objects)
      if (std::find(rec.truth_ids.begin(), rec.truth_ids.end(), o.id) != rec.truth_ids.end()) boxes.push_back(o.truth);
    round_truth.push_back(boxes);
    run.targets.push_back(rec);
  }
  const PinholeCamera& K = scene.robot.camera.intrinsics;
  for (std::size_t i = 0; i < a.frames.size(); ++i) {
    SimFrameRecord r = frame_record(a.frames[i], robot.truth().at(i));
    if (r.target_index >= 0 && !round_truth.at(static_cast<std::size_t>(r.target_index)).empty()) {
      r.target_complete = true;
      for (const GravityBox& b : round_truth[static_cast<std::size_t>(r.target_index)])
        r.target_complete = r.target_complete && box_inside_image(K, r.T_world_camera_true, b);
    }
    run.frames.push_back(r);
  }
  const SlamCounters& n = slam.counters();
  run.tracking_fallbacks = n.fallbacks;
  run.tracking_odometry_only = n.odometry_only;
  run.tracking_structural_yaw = n.structural_yaw;
  run.tracking_wall_position = n.wall_position;
  run.occupancy = slam.shared_octomap();
  run.objects = slam.shared_objects();
  run.planning_time_s = a.planning_time_s;
  run.execution_time_s = a.execution_time_s;
  run.look_around_time_s = a.look_around_time_s;
  run.chassis_path_length_m = a.chassis_path_length_m;
  run.wall_time_s = a.wall_time_s;
  run.ms_render = robot.ms_render();
  run.ms_sensor = robot.ms_sensor();
  run.ms_tracking = n.ms_tracking;
  run.ms_octomap = n.ms_cloud + n.ms_octomap;
  run.ms_objects = n.ms_objects;
  return run;
}

}  // namespace

OPO_CONFIG_IO(SimConfig, visit_sim_config)

Status load_config_file(const std::string& path, SimConfig* c) { return config::read_config_file(path, c); }

bool box_inside_image(const PinholeCamera& K, const Eigen::Isometry3d& T_wc, const GravityBox& box) {
  const Eigen::Isometry3d T_cw = T_wc.inverse();
  for (const Eigen::Vector3d& c : box.corners()) {
    const Eigen::Vector3d p = T_cw * c;
    if (!(p.z() > 0.05)) return false;
    const double u = K.fx * p.x() / p.z() + K.cx, v = K.fy * p.y() / p.z() + K.cy;
    if (u < 0 || u > K.width || v < 0 || v > K.height) return false;
  }
  return true;
}

SimTrajectories sim_trajectories(const SimRun& run) {
  SimTrajectories tr;
  for (const auto& f : run.frames) {
    tr.t_s.push_back(f.t_s);
    tr.truth.push_back(f.T_world_camera_true);
    tr.used.push_back(f.T_world_camera_used);
    tr.odometry.push_back(f.T_world_camera_odom);
  }
  return tr;
}

Result<SimRun> run_closed_loop(const Scene& full_scene, const SimConfig& config, const SimProgress& progress,
                               const SimFrameSink& sink) {
  // The sensor at the config's image scale: the robot model's camera, scaled (pixel centres at
  // integer coordinates map to pixel centres), is what every component of the loop sees.
  Scene scaled;
  if (config.sim.image_scale != 1.0) {
    scaled = full_scene;
    const double f = config.sim.image_scale;
    PinholeCamera& K = scaled.robot.camera.intrinsics;
    K.fx *= f;
    K.fy *= f;
    K.cx = (K.cx + 0.5) * f - 0.5;
    K.cy = (K.cy + 0.5) * f - 0.5;
    K.width = static_cast<int>(std::lround(K.width * f));
    K.height = static_cast<int>(std::lround(K.height * f));
    scaled.robot.camera.fov_margin_x_px *= f;
    scaled.robot.camera.fov_margin_y_px *= f;
  }
  const Scene& scene = config.sim.image_scale != 1.0 ? scaled : full_scene;
  if (scene.objects.empty()) return Status::invalid_argument("scene '" + scene.name + "' has no objects");
  if (Status s = config.validate(); !s) return s;
  SimRobotConfig rc = config.sim;
  rc.localised = !config.slam.track;
  SimRobot robot(scene, rc);
  ObjectSlam slam(config.slam);
  const std::string prefix = std::string("[") + plan_method_name(config.active.method) + "] ";
  ActiveMapper::Progress say;
  if (progress) say = [&](const std::string& line) { progress(prefix + line); };
  ActiveMapper::FrameSink frame_sink;
  if (sink) frame_sink = [&](const RgbdFrame& f, const ActiveFrame& rec) { return sink(f, rec.T_world_camera_odom); };
  Workspace ws;
  ws.min = Eigen::Vector3d(scene.room_min.x(), scene.room_min.y(), -0.2);
  ws.max = Eigen::Vector3d(scene.room_max.x(), scene.room_max.y(), scene.wall_height_m + 0.3);
  ActiveMapper mapper(robot, slam, config.active, config.planner, ws, say, frame_sink);
  auto run = mapper.run();
  if (!run) return run.status();
  return assemble(scene, config, *run, robot, slam);
}

}  // namespace opo
