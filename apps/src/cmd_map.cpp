// opo map: offline mapping of a TUM RGB-D dataset into an OctoMap and an object map.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <ostream>

#include "commands.h"
#include "map_outputs.h"
#include "opo/core/io.h"
#include "opo/core/output_set.h"
#include "opo/core/json.h"
#include "opo/core/log.h"
#include "opo/datasets/tum.h"
#include "opo/eval/recording_metrics.h"
#include "opo/mapping/object_map.h"
#include "opo/mapping/occupancy_map.h"
#include "opo/sim/closed_loop.h"
#include "opo/slam/recording.h"

namespace opo::apps {
namespace {

namespace fs = std::filesystem;

struct MapOptions {
  std::string dataset, out, config, intrinsics;
  double depth_scale = 0.0;
  bool use_groundtruth = false;
  BagTopics topics;
  double resolution = 0.0;  // 0: from the config (default 0.05)
  int stride = 0;            // 0: from the config (default 2)
};

int run_map(const MapOptions& o, std::ostream& out, std::ostream& err) {
  const char* cmd = "map";
  auto recording = recording_options(o.intrinsics, o.depth_scale);
  if (!recording) return report_error(err, cmd, recording.status());
  const TumOptions& topt = *recording;
  // The recordings' preset, then the user's file (the slam section is used), then the flags.
  auto loaded = load_run_config("tum_rgbd.yaml", o.config);
  if (!loaded) return report_error(err, cmd, loaded.status());
  const SimConfig& file_cfg = *loaded;
  ObjectSlamConfig mcfg = file_cfg.slam;
  if (o.resolution > 0) mcfg.octomap.resolution_m = o.resolution;
  if (o.stride > 0) mcfg.octomap.pixel_stride = o.stride;
  if (o.use_groundtruth) mcfg.track = false;
  std::shared_ptr<void> scratch;  // a bag's frames, written out for the run
  auto ds = open_recording(o.dataset, topt, o.topics, &scratch);
  if (!ds) return report_error(err, cmd, ds.status());
  if (o.use_groundtruth && !ds->has_groundtruth) {
    return report_error(err, cmd, Status::invalid_argument("--use-groundtruth-poses: '" + o.dataset + "' has no groundtruth.txt"));
  }
  // The output set appears whole at the end, or not at all (a failed run leaves --out as it was).
  auto output = OutputSet::begin(o.out);
  if (!output) return report_error(err, cmd, output.status());
  const bool has_masks = std::any_of(ds->frames.begin(), ds->frames.end(), [](const auto& f) { return !f.mask_path.empty(); });
  log::info(log::cat(ds->frames.size(), " frames; objects from ",
                     has_masks             ? "instance masks"
                     : ds->has_detections ? "2-D detections"
                                          : "geometric segmentation",
                     "; poses from ",
                     o.use_groundtruth ? "groundtruth.txt" : ds->has_groundtruth ? "the tracker (first frame at its ground-truth pose)"
                                                                                 : "the tracker (first frame: level camera at the origin)",
                     !o.use_groundtruth && ds->has_odometry ? ", odometry.txt its prior" : ""));

  auto mapped = map_recording(*ds, mcfg, [](std::size_t i, std::size_t n, double fps) {
    log::info(log::cat("frame ", i, "/", n, " (", 100 * i / n, "%) ", static_cast<int>(fps * 10) / 10.0, " fps"));
  });
  if (!mapped) return report_error(err, cmd, mapped.status());
  if (Status s = require_mapped(*ds, mapped->slam->counters()); !s) return report_error(err, cmd, s);
  const ObjectSlam& slam = *mapped->slam;
  const OccupancyMap& occ = slam.octomap();
  const ObjectMap& objects = slam.objects();
  const std::vector<Eigen::Isometry3d>& path = slam.trajectory();
  const std::vector<double>& stamps = slam.timestamps_s();
  const SlamCounters& counts = slam.counters();
  const int frames_without_pose = counts.without_pose;
  const bool tracked = mcfg.track;
  const double ms_load = mapped->ms_load + counts.ms_cloud, ms_octomap = counts.ms_octomap, ms_objects = counts.ms_objects;
  // Tracking report: per-frame status, and the accuracy against ground truth when there is one.
  json::Json tracking = nullptr;
  if (tracked) {
    for (std::size_t i = 0; i < mapped->tracking.size(); ++i) {
      if (!mapped->tracking[i].ok()) log::warn(log::cat("tracking fell back at t = ", stamps[i], ": ", mapped->tracking[i].failure));
    }
    std::string warning;
    tracking = recording_tracking_json(*ds, *mapped, &warning);
    if (!warning.empty()) log::warn(warning);
  }

  // ---- outputs, into the staging folder, then put in place together
  const json::Json j = object_map_json(objects);
  const OutputSet& set = **output;
  const std::string tum = format_tum_trajectory(stamps, path, "camera trajectory used for mapping (T_world_camera)");
  const double n = std::max<double>(1, path.size());
  json::Json timing = {{"frames", path.size()},
                       {"load_and_cloud_ms_per_frame", ms_load / n},
                       {"tracking_ms_per_frame", counts.ms_tracking / n},
                       {"octomap_ms_per_frame", ms_octomap / n},
                       {"objects_ms_per_frame", ms_objects / n},
                       {"total_s", mapped->total_s}};
  std::ostringstream cfg_used;
  SimConfig used = file_cfg;
  used.slam = mcfg;
  cfg_used << "# opo map " << kOpoVersion << ": the configuration of this run (opo map reads its slam section)\n# dataset: "
           << o.dataset << "\n# intrinsics: [" << ds->intrinsics.fx << ", " << ds->intrinsics.fy << ", " << ds->intrinsics.cx
           << ", " << ds->intrinsics.cy << "], depth_scale: " << ds->depth_scale << "\n"
           << config_to_yaml(used);
  std::vector<unsigned char> png = render_map_png(occ, objects, path);
  for (Status s : {set.write("objects.json", json::dump(j)),
                   occ.write(set.path("octomap.bt")),
                   occ.write(set.path("octomap.ot")),
                   write_map_exports(set, occ, objects),
                   set.write("trajectory.tum", tum),
                   set.write("timing.json", json::dump(timing)),
                   tracking.is_null() ? Status::ok() : set.write("tracking.json", json::dump(tracking)),
                   set.write("config_used.yaml", cfg_used.str()),
                   set.write("map.png", std::string(png.begin(), png.end()))}) {
    if (!s) return report_error(err, cmd, s);
  }
  if (Status s = (*output)->commit(); !s) return report_error(err, cmd, s);
  if (tracked) {
    out << "tracked " << mapped->tracking.size() << " frames, " << counts.fallbacks
        << " fell back to the motion prediction (not mapped)";
    if (tracking.contains("ate_rmse_m"))
      out << "; ATE RMSE " << std::round(tracking["ate_rmse_m"].get<double>() * 1e4) / 1e4 << " m, max "
          << std::round(tracking["ate_max_m"].get<double>() * 1e4) / 1e4 << " m against groundtruth.txt";
    out << "\n";
  }
  out << "mapped " << counts.mapped << " frames (" << ds->skipped_frames << " skipped, " << frames_without_pose
      << " without a pose) with " << (tracked ? "tracked" : "ground-truth") << " poses; " << objects.objects().size() << " objects, "
      << occ.num_occupied() << " occupied voxels\nwrote " << o.out
      << "/: objects.json, octomap.bt, octomap.ot, map.pcd, map.ply, objects/<id>.ply, ellipsoids.ply, trajectory.tum, "
         "timing.json, "
         "config_used.yaml, map.png\n";
  return 0;
}

}  // namespace

Command make_map_command() {
  auto o = std::make_shared<MapOptions>();
  Command c;
  c.setup = [o](CLI::App& app) {
    CLI::App* sub = app.add_subcommand("map", "Map an RGB-D recording (TUM layout or ROS bag): OctoMap + object map (boxes, ellipsoids, clusters)");
    sub->add_option("--dataset", o->dataset, "recording: a folder in the TUM (rgb.txt, depth.txt, groundtruth.txt, camera.yaml), ICL-NUIM (associations.txt) or 7-Scenes/3DMatch (frame-*.color.png) layout, or a ROS bag (.bag)")->required();
    sub->add_option("--out", o->out, "output folder")->required();
    sub->add_option("--config", o->config, "config YAML over the recordings' preset (config/tum_rgbd.yaml): its slam section (octomap, objects, tracking); every run's config_used.yaml is a complete example");
    sub->add_option("--intrinsics", o->intrinsics, "\"fx fy cx cy\" (overrides camera.yaml)");
    sub->add_option("--depth-scale", o->depth_scale, "depth PNG units per metre (default: camera.yaml or 5000)")
        ->check(finite_positive());
    sub->add_flag("--use-groundtruth-poses", o->use_groundtruth, "use groundtruth.txt as camera poses instead of tracking the camera");
    add_bag_flags(sub, &o->topics);
    sub->add_option("--resolution", o->resolution, "OctoMap resolution (m), overrides the config (default 0.05)")->check(finite_in(0.01, 1.0));
    sub->add_option("--pixel-stride", o->stride, "use every n-th pixel for the OctoMap, overrides the config (default 2)")->check(CLI::Range(1, 16));
    return sub;
  };
  c.run = [o](std::ostream& out, std::ostream& err) { return run_map(*o, out, err); };
  return c;
}

}  // namespace opo::apps
