// opo run: from a recording to observation plans (docs/run.md). Maps the recording, levels the
// map on its floor, scores every object cluster and plans for the ones not yet observed well.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <memory>
#include <ostream>
#include <sstream>

#include "commands.h"
#include "map_outputs.h"
#include "opo/active/recording_plans.h"
#include "opo/core/io.h"
#include "opo/core/json.h"
#include "opo/core/log.h"
#include "opo/core/output_set.h"
#include "opo/datasets/tum.h"
#include "opo/eval/recording_metrics.h"
#include "opo/planning/plan_io.h"
#include "opo/planning/plan_metrics.h"
#include "opo/planning/timing.h"
#include "opo/robot/robot_model.h"
#include "opo/slam/recording.h"
#include "plan_figure.h"

namespace opo::apps {
namespace {

struct RunOptions {
  std::string dataset, out, config, intrinsics, start;
  std::string robot;  // empty: the data folder's robot/config/wam_diffdrive.yaml
  std::string method;
  double depth_scale = 0.0;
  bool use_groundtruth = false;
  BagTopics topics;
};

json::Json isometry_json(const Eigen::Isometry3d& T) {
  json::Json rows = json::Json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({T.matrix()(r, 0), T.matrix()(r, 1), T.matrix()(r, 2), T.matrix()(r, 3)});
  return rows;
}

std::string fixed(double v, int digits) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(digits) << v;
  return os.str();
}

int run_run(const RunOptions& o, std::ostream& out, std::ostream& err) {
  const char* cmd = "run";
  // ---- inputs
  auto recording = recording_options(o.intrinsics, o.depth_scale);
  if (!recording) return report_error(err, cmd, recording.status());
  const TumOptions& topt = *recording;
  std::optional<Eigen::Vector3d> start;
  if (!o.start.empty()) {
    auto v = parse_number_list(o.start, "--start (x y yaw)", 3);
    if (!v) return report_error(err, cmd, v.status());
    start = Eigen::Vector3d((*v)[0], (*v)[1], (*v)[2]);
  }
  std::shared_ptr<void> scratch;  // a bag's frames, written out for the run
  auto ds = open_recording(o.dataset, topt, o.topics, &scratch);
  if (!ds) return report_error(err, cmd, ds.status());
  // The recordings' preset; a robot's recording with odometry.txt also gets the wheeled robot's
  // tracking (odometry prior, structural references), as opo sim's recordings are made with.
  std::vector<std::string> presets = {"tum_rgbd.yaml"};
  if (ds->has_odometry) presets.push_back("wheeled_robot.yaml");
  auto loaded = load_run_config(presets.front(), "");
  if (!loaded) return report_error(err, cmd, loaded.status());
  SimConfig cfg = *loaded;
  for (std::size_t k = 1; k < presets.size(); ++k) {
    auto path = find_preset(presets[k]);
    if (!path) return report_error(err, cmd, path.status());
    if (Status s = load_config_file(*path, &cfg); !s) return report_error(err, cmd, s);
  }
  if (!o.config.empty())
    if (Status s = load_config_file(o.config, &cfg); !s) return report_error(err, cmd, s);
  if (o.use_groundtruth) cfg.slam.track = false;
  if (!o.method.empty()) cfg.active.method = o.method == "orbit" ? PlanMethod::kOrbit : PlanMethod::kOpo;
  auto robot = load_robot_yaml(o.robot.empty() ? default_robot_yaml() : o.robot);
  if (!robot) return report_error(err, cmd, robot.status());
  auto kin = std::make_shared<const Kinematics>(*robot);
  if (o.use_groundtruth && !ds->has_groundtruth)
    return report_error(err, cmd, Status::invalid_argument("--use-groundtruth-poses: '" + o.dataset + "' has no groundtruth.txt"));
  auto output = OutputSet::begin(o.out);
  if (!output) return report_error(err, cmd, output.status());
  const OutputSet& set = **output;

  // ---- 1. map
  // Motion-capture poses are gravity-aligned; tracked ones drift, and the floor then says where up is.
  const bool gravity_aligned = !cfg.slam.track;
  std::string preset_names;
  for (const std::string& p : presets) preset_names += (preset_names.empty() ? "" : " + ") + p;
  log::info(log::cat("[1/4] mapping ", ds->frames.size(), " frames (config: ", preset_names,
                     o.config.empty() ? "" : " + " + o.config, "), poses from ",
                     cfg.slam.track ? (gravity_aligned ? "the tracker (first frame at its ground-truth pose)"
                                                       : "the tracker (first frame: level camera at the origin)")
                                    : "groundtruth.txt"));
  std::size_t last_decile = 0;
  auto progress = [&](std::size_t i, std::size_t n, double fps) {
    const std::size_t decile = 10 * i / n;
    if (decile == last_decile) return;
    last_decile = decile;
    log::info(log::cat("  frame ", i, "/", n, " (", 100 * i / n, " %), ", static_cast<int>(fps * 10) / 10.0, " fps"));
  };
  auto first = map_recording(*ds, cfg.slam, progress);
  if (!first) return report_error(err, cmd, first.status());
  const SlamCounters& c1 = first->slam->counters();
  if (Status s = require_mapped(*ds, c1); !s) return report_error(err, cmd, s);
  json::Json tracking = nullptr;
  if (cfg.slam.track) {
    std::string warning;
    tracking = recording_tracking_json(*ds, *first, &warning);
    if (!warning.empty()) log::warn(warning);
  }

  // ---- 2. level: the floor at z = 0, gravity along -z
  log::info(std::string("[2/4] levelling: floor plane from ") + std::to_string(std::min<int>(cfg.run.floor_frames, c1.mapped)) +
            " frames" + (gravity_aligned ? " (poses gravity-aligned: height only)" : ""));
  auto pts = mapped_points(*ds, *first, cfg.run.floor_frames, cfg.run.floor_pixel_stride);
  if (!pts) return report_error(err, cmd, pts.status());
  auto floor = estimate_floor(*pts, cfg.run.floor);
  if (!floor) return report_error(err, cmd, Status::infeasible("no floor found in the recording: " + floor.status().message()));
  const Eigen::Isometry3d T_level = levelling_transform(*floor, !gravity_aligned);
  log::info(log::cat("  floor: tilt ", fixed(floor->tilt_deg, 2), " deg, height ", fixed(floor->height_m, 3), " m, ",
                     floor->inliers, " inlier points"));
  // Map again at the levelled poses: the maps and objects are built in the levelled frame.
  TumDataset levelled = *ds;
  for (std::size_t i = 0; i < levelled.frames.size(); ++i) {
    levelled.frames[i].T_world_camera.reset();
    if (i < first->mapped_pose.size() && first->mapped_pose[i]) levelled.frames[i].T_world_camera = T_level * *first->mapped_pose[i];
  }
  ObjectSlamConfig cfg2 = cfg.slam;
  cfg2.track = false;
  log::info("[3/4] mapping in the levelled frame");
  last_decile = 0;
  auto mapped = map_recording(levelled, cfg2, progress);
  if (!mapped) return report_error(err, cmd, mapped.status());
  const ObjectSlam& slam = *mapped->slam;

  // ---- 4. score the clusters and plan
  const Eigen::Vector3d from = start ? *start : chassis_under_camera(slam.trajectory().back());
  log::info(log::cat("[4/4] planning (", plan_method_name(cfg.active.method), ") from (", fixed(from.x(), 2), ", ",
                     fixed(from.y(), 2), ", ", fixed(from.z(), 2), ")", start ? "" : ", the chassis under the last camera"));
  auto plans = plan_recording(kin, slam.octomap(), cfg.slam.octomap.resolution_m, slam.objects(), from, cfg.run, cfg.active,
                              cfg.planner, [](const std::string& line) { log::info("  " + line); });
  if (!plans) return report_error(err, cmd, plans.status());

  // ---- outputs, staged and put in place together
  json::Json objects = object_map_json(slam.objects());
  objects["clusters"] = json::Json::array();
  json::Json plan_rows = json::Json::array();
  std::vector<MapFigurePath> figure_paths;
  std::vector<PlanMetrics> metrics(plans->size());  // per cluster with a plan, for the report
  for (std::size_t i = 0; i < plans->size(); ++i) {
    const ClusterPlan& cp = (*plans)[i];
    json::Json ids = json::Json::array();
    for (int id : cp.cluster.object_ids) ids.push_back(std::to_string(id));
    json::Json row = {{"id", cp.cluster.id},
                      {"object_ids", ids},
                      {"center", json::from_vector(cp.cluster.box.center)},
                      {"yaw_rad", cp.cluster.box.yaw_rad},
                      {"extent", json::from_vector(cp.cluster.box.extent)},
                      {"observed_share", cp.coverage.share()},
                      {"surface_samples", cp.coverage.samples},
                      {"status", cp.status}};
    if (cp.plan) {
      const Plan& plan = *cp.plan;
      const std::string dir = "plans/" + std::to_string(cp.cluster.id) + "/";
      const TimedTrajectory timing = time_parameterize(*kin, plan.trajectory);
      const PlanMetrics& m = metrics[i] = evaluate_plan(*kin, plan.trajectory, timing, cp.target, cp.map.get(), plan.planning_time_s);
      const PlanPhaseMetrics phases = evaluate_plan_phases(*kin, plan, cp.target, cp.map.get());
      const std::vector<unsigned char> png =
          render_plan_png(*kin, plan, cp.target, m, "opo run: cluster " + std::to_string(cp.cluster.id));
      for (Status s : {set.write(dir + "plan.json", plan_to_json(*kin, plan, cp.target, timing, m, phases)),
                       set.write(dir + "camera.tum", camera_trajectory_tum(*kin, plan.trajectory, timing)),
                       set.write(dir + "plan.png", std::string(png.begin(), png.end()))})
        if (!s) return report_error(err, cmd, s);
      row["plan"] = {{"order", cp.order},
                     {"folder", dir},
                     {"complete", plan.complete},
                     {"incomplete_reason", plan.incomplete_reason},
                     {"chassis_path_length_m", m.chassis_path_length_m},
                     {"execution_time_s", m.execution_time_s},
                     {"planning_time_s", plan.planning_time_s},
                     {"collisions", m.collision_count},
                     {"observation_completeness", phases.observation.completeness_rate}};
      MapFigurePath fp;
      for (const StateVector& st : plan.trajectory.states) fp.xy.push_back(st.head<2>());
      fp.label = std::to_string(cp.order + 1) + ": cluster " + std::to_string(cp.cluster.id);
      figure_paths.push_back(fp);
      plan_rows.push_back(row);
    }
    objects["clusters"].push_back(row);
  }
  const std::vector<unsigned char> png = render_map_png(
      slam.octomap(), slam.objects(), slam.trajectory(), figure_paths,
      "opo run: obstacles (grey), objects (red boxes, orange ellipsoids), camera path (blue), plans (coloured, dot = start)",
      std::max(cfg.planner.floor_clearance_m, cfg.active.obstacle_min_height_m));
  json::Json run_json = {
      {"dataset", o.dataset},
      {"frames", ds->frames.size()},
      {"mapped_frames", slam.counters().mapped},
      {"poses", cfg.slam.track ? "tracked" : "groundtruth"},
      {"floor",
       {{"normal", json::from_vector(floor->plane.normal)},
        {"offset", floor->plane.offset},
        {"tilt_deg", floor->tilt_deg},
        {"height_m", floor->height_m},
        {"inliers", floor->inliers},
        {"rotated", !gravity_aligned}}},
      {"T_levelled_recording", isometry_json(T_level)},
      {"start", json::from_vector(from)},
      {"method", plan_method_name(cfg.active.method)},
      {"clusters", objects["clusters"]}};
  if (!tracking.is_null()) run_json["tracking"] = tracking;

  std::ostringstream report;
  report << "# opo run: " << o.dataset << "\n\n![map and plans](map.png)\n\n"
         << ds->frames.size() << " frames, " << slam.counters().mapped << " mapped with "
         << (cfg.slam.track ? "tracked" : "ground-truth") << " poses";
  if (tracking.contains("ate_rmse_m")) report << " (ATE RMSE " << fixed(tracking["ate_rmse_m"].get<double>(), 4) << " m)";
  report << ". Floor: tilt " << fixed(floor->tilt_deg, 2) << "°, height " << fixed(floor->height_m, 3) << " m in the recording's frame; "
         << (gravity_aligned ? "the frame is gravity-aligned, shifted to put the floor at z = 0."
                             : "rotated and shifted to put the floor at z = 0.")
         << "\n\n| cluster | objects | extent (m) | observed | status | plan | path (m) | time (s) |\n"
            "|---|---|---|---|---|---|---|---|\n";
  std::ostringstream table;
  table << "cluster  objects  observed  status / plan\n";
  for (std::size_t i = 0; i < plans->size(); ++i) {
    const ClusterPlan& cp = (*plans)[i];
    std::string ids;
    for (int id : cp.cluster.object_ids) ids += (ids.empty() ? "" : ",") + std::to_string(id);
    const Eigen::Vector3d& e = cp.cluster.box.extent;
    report << "| " << cp.cluster.id << " | " << ids << " | " << fixed(e.x(), 2) << " × " << fixed(e.y(), 2) << " × "
           << fixed(e.z(), 2) << " | " << std::lround(100 * cp.coverage.share()) << " % | " << cp.status << " | ";
    table << std::setw(7) << cp.cluster.id << "  " << std::setw(7) << ids << "  " << std::setw(6)
          << std::lround(100 * cp.coverage.share()) << " %  ";
    if (cp.plan) {
      const PlanMetrics& m = metrics[i];
      const std::string verdict = cp.plan->complete ? "complete" : "incomplete";
      report << "[" << verdict << "](plans/" << cp.cluster.id << "/plan.png) | " << fixed(m.chassis_path_length_m, 1) << " | "
             << fixed(m.execution_time_s, 1) << " |\n";
      table << "plan " << cp.order + 1 << ": " << verdict << ", " << fixed(m.chassis_path_length_m, 1) << " m, "
            << fixed(m.execution_time_s, 1) << " s" << (cp.plan->complete ? "" : " (" + cp.plan->incomplete_reason + ")") << "\n";
    } else {
      report << "– | | |\n";
      table << cp.status << "\n";
    }
  }
  std::ostringstream cfg_used;
  SimConfig used = cfg;
  cfg_used << "# opo run " << kOpoVersion << ": the configuration of this run (sections slam, planner, active, run)\n# presets: "
           << preset_names << (o.config.empty() ? "" : " + " + o.config) << "\n# dataset: "
           << o.dataset << "\n# intrinsics: [" << ds->intrinsics.fx << ", " << ds->intrinsics.fy << ", " << ds->intrinsics.cx
           << ", " << ds->intrinsics.cy << "], depth_scale: " << ds->depth_scale << "\n"
           << config_to_yaml(used);
  const std::string tum = format_tum_trajectory(slam.timestamps_s(), slam.trajectory(),
                                                "camera trajectory in the levelled frame (T_world_camera)");
  for (Status s : {set.write("objects.json", json::dump(objects)), set.write("run.json", json::dump(run_json)),
                   slam.octomap().write(set.path("octomap.bt")), slam.octomap().write(set.path("octomap.ot")),
                   write_map_exports(set, slam.octomap(), slam.objects()),
                   set.write("trajectory.tum", tum), set.write("map.png", std::string(png.begin(), png.end())),
                   set.write("report.md", report.str()), set.write("config_used.yaml", cfg_used.str())})
    if (!s) return report_error(err, cmd, s);
  if (Status s = (*output)->commit(); !s) return report_error(err, cmd, s);
  out << table.str() << "floor: tilt " << fixed(floor->tilt_deg, 2) << " deg, height " << fixed(floor->height_m, 3)
      << " m; " << slam.objects().objects().size() << " objects, " << plans->size() << " clusters, " << plan_rows.size()
      << " plans\nwrote " << o.out
      << "/: report.md, map.png, run.json, objects.json, plans/<cluster>/{plan.json,camera.tum,plan.png}, octomap.bt, "
         "octomap.ot, map.pcd, map.ply, objects/<id>.ply, ellipsoids.ply, trajectory.tum, config_used.yaml\n";
  return 0;
}

}  // namespace

Command make_run_command() {
  auto o = std::make_shared<RunOptions>();
  Command c;
  c.setup = [o](CLI::App& app) {
    CLI::App* sub = app.add_subcommand(
        "run", "From a recording to observation plans: map, level on the floor, score each object cluster, plan for the ones not observed well");
    sub->add_option("--dataset", o->dataset, "recording: a folder in the TUM (rgb.txt, depth.txt, optional groundtruth.txt, camera.yaml), ICL-NUIM (associations.txt) or 7-Scenes/3DMatch (frame-*.color.png) layout, or a ROS bag (.bag)")->required();
    sub->add_option("--out", o->out, "output folder")->required();
    sub->add_option("--robot", o->robot, "robot YAML (default: wam_diffdrive.yaml of the data folder, see --data-dir)");
    sub->add_option("--start", o->start, "robot's chassis pose \"x y yaw\" in the levelled frame (default: under the last camera)");
    sub->add_option("--config", o->config, "config YAML over config/tum_rgbd.yaml: sections slam, planner, active, run (see config_used.yaml of any run)");
    sub->add_option("--method", o->method, "opo (optimised, default) or orbit (baseline)")->check(CLI::IsMember({"opo", "orbit"}));
    sub->add_option("--intrinsics", o->intrinsics, "\"fx fy cx cy\" (overrides camera.yaml)");
    sub->add_option("--depth-scale", o->depth_scale, "depth PNG units per metre (default: camera.yaml or 5000)")->check(finite_positive());
    sub->add_flag("--use-groundtruth-poses", o->use_groundtruth, "use groundtruth.txt as camera poses instead of tracking the camera");
    add_bag_flags(sub, &o->topics);
    return sub;
  };
  c.run = [o](std::ostream& out, std::ostream& err) { return run_run(*o, out, err); };
  return c;
}

}  // namespace opo::apps
