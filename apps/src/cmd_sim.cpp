// opo sim: closed-loop active object mapping in the simulator, optimised method vs orbiting.
#include <filesystem>
#include <future>
#include <memory>
#include <mutex>
#include <ostream>

#include "commands.h"
#include "map_outputs.h"
#include "opo/core/geometry.h"
#include "opo/core/io.h"
#include "opo/core/output_set.h"
#include "opo/core/log.h"
#include "opo/datasets/tum.h"
#include "opo/eval/sim_metrics.h"
#include "opo/sim/closed_loop.h"
#include "opo/sim/scene.h"
#include "sim_job.h"
#include "sim_report.h"


namespace opo::apps {
namespace {

namespace fs = std::filesystem;

struct SimOptions {
  std::string scene, method = "both", out, config, fidelity = "full";
  bool save_frames = false, describe = false, true_poses = false;
  double frame_rate_hz = 0.0;  // 0: the config's
  std::uint64_t seed = 1;
};

int run_sim(const SimOptions& o, std::ostream& out, std::ostream& err) {
  const std::string cmd = "sim";
  std::string path;
  Result<Scene> scene = load_sim_scene(o.scene, "--scene", &path);
  if (!scene) return report_error(err, cmd, scene.status());
  if (o.describe) {
    out << "scene " << scene->name << " (" << path << "): room " << scene->room_min.transpose() << " .. "
        << scene->room_max.transpose() << "\n";
    for (const auto& ob : scene->objects) {
      out << "  " << ob.id << " (" << ob.label << ", cluster " << ob.cluster << "): centre " << ob.truth.center.transpose()
          << ", extent " << ob.truth.extent.transpose() << ", yaw " << ob.truth.yaw_rad;
      std::vector<double> others;  // equally tight boxes at another yaw (more than 0.1 degree off)
      for (double y : ob.truth_equivalent_yaws_rad)
        if (std::abs(y - ob.truth.yaw_rad) > 0.1 * kPi / 180.0) others.push_back(y);
      if (!others.empty()) {
        out << " (as tight at yaw";
        for (double y : others) out << " " << y;
        out << ")";
      }
      out << "\n";
    }
    return 0;
  }
  std::vector<PlanMethod> methods;
  if (o.method == "opo" || o.method == "both") methods.push_back(PlanMethod::kOpo);
  if (o.method == "orbit" || o.method == "both") methods.push_back(PlanMethod::kOrbit);
  // The simulator's preset (and the quick one over it), then the user's file, then the flags.
  auto loaded = load_sim_config(o.fidelity == "quick", o.config);
  if (!loaded) return report_error(err, cmd, loaded.status());
  SimConfig base = *loaded;
  if (o.frame_rate_hz > 0) base.sim.executor.frame_rate_hz = o.frame_rate_hz;
  if (o.true_poses) base.slam.track = false;
  // The output set appears whole at the end, or not at all (a failed run leaves --out as it was).
  auto output = OutputSet::begin(o.out);
  if (!output) return report_error(err, cmd, output.status());
  const OutputSet& set = **output;
  const fs::path staging = set.staging();
  for (PlanMethod m : methods) {
    std::error_code ec;
    fs::create_directories(staging / plan_method_name(m), ec);
    if (ec) return report_error(err, cmd, Status::io_error("cannot create '" + o.out + "/" + plan_method_name(m) + "': " + ec.message()));
  }
  log::info(log::cat("scene ", scene->name, ": ", scene->objects.size(), " objects; running ", o.method,
                     methods.size() > 1 ? " (both methods in parallel)" : ""));
  std::mutex say_mutex;
  auto progress = [&](const std::string& line) {
    std::lock_guard<std::mutex> lock(say_mutex);
    log::info(line);
  };
  // Each method in its own thread (2 cores): independent renderer, maps and random streams.
  std::vector<std::future<Result<SimRun>>> jobs;
  for (PlanMethod m : methods) {
    jobs.push_back(std::async(std::launch::async, [&, m]() -> Result<SimRun> {
      const SimConfig cfg = sim_config_for(base, m, o.seed);
      std::unique_ptr<TumWriter> writer;
      SimFrameSink sink;
      if (o.save_frames) {
        writer = std::make_unique<TumWriter>((staging / plan_method_name(m) / "frames").string(),
                                             scene->robot.camera.intrinsics);
        sink = [&writer](const RgbdFrame& f, const std::optional<Eigen::Isometry3d>& odom) { return writer->add(f, odom); };
      }
      auto run = run_closed_loop(*scene, cfg, progress, sink);
      if (run && writer) {
        if (Status s = writer->finish(); !s) return s;
      }
      return run;
    }));
  }
  std::vector<SimRun> runs;
  for (auto& j : jobs) {
    auto r = j.get();
    if (!r) return report_error(err, cmd, r.status());
    runs.push_back(std::move(*r));
  }
  std::vector<SimMetrics> metrics;
  for (const SimRun& r : runs) {
    metrics.push_back(compute_sim_metrics(*scene, r));
    const SimConfig used = sim_config_for(base, r.method == "orbit" ? PlanMethod::kOrbit : PlanMethod::kOpo, o.seed);
    if (Status s = write_sim_run(*scene, r, metrics.back(), config_used_yaml(used, "opo sim", scene->name),
                                 staging / r.method);
        !s)
      return report_error(err, cmd, s);
  }
  if (base.sim.fidelity != SimFidelity::kFull)
    out << "FIDELITY " << sim_fidelity_name(base.sim.fidelity) << " (reduced preset, for iteration only)\n";
  out << "scene " << scene->name << " (mapping with " << (runs.front().true_poses ? "true" : "estimated") << " poses)\n"
      << sim_summary_table(metrics);
  if (runs.size() == 2) {
    std::vector<const SimRun*> rp = {&runs[0], &runs[1]};
    const std::string fig = scene->name + "_top.png";
    const std::vector<unsigned char> png = render_sim_png(*scene, rp, scene->name + ": ours (opo) vs orbiting" + fidelity_title_suffix(runs[0].fidelity));
    for (Status s : {set.write(fig, std::string(png.begin(), png.end())),
                     set.write("report.md", sim_report_markdown(*scene, metrics, fig))}) {
      if (!s) return report_error(err, cmd, s);
    }
  }
  if (Status s = (*output)->commit(); !s) return report_error(err, cmd, s);
  if (runs.size() == 2) {
    out << "wrote " << o.out << "/report.md, " << scene->name << "_top.png and";
  } else {
    out << "wrote";
  }
  for (const auto& r : runs) out << " " << o.out << "/" << r.method << "/";
  out << " (metrics.json, objects.json, trajectory.tum, ground_truth.tum, odometry.tum, frames.csv, config_used.yaml, map.png, "
         "octomap.bt, plans/"
      << (o.save_frames ? ", frames/" : "") << ")\n";
  return 0;
}

}  // namespace

Command make_sim_command() {
  auto o = std::make_shared<SimOptions>();
  Command c;
  c.setup = [o](CLI::App& app) {
    CLI::App* sub = app.add_subcommand("sim", "Closed-loop active object mapping in the simulator: opo vs orbiting");
    sub->add_option("--scene", o->scene, "bundled scene name (bedroom, living_room, suv), a scene YAML file, or generated:N (opo scene generate --seed N)")->required();
    sub->add_option("--method", o->method, "opo, orbit or both (default both)")
        ->check(CLI::IsMember({"opo", "orbit", "both"}));
    sub->add_option("--out", o->out, "output folder");
    sub->add_option("--config", o->config,
                    "config YAML over the simulator's preset (config/sim.yaml): sections slam, planner, active, sim; "
                    "every run's config_used.yaml is a complete example");
    sub->add_option("--fidelity", o->fidelity, "full (default) or quick: config/sim_quick.yaml over the preset, for fast "
                    "iteration (half resolution, 5 Hz); its outputs say so")
        ->check(CLI::IsMember({"full", "quick"}));
    sub->add_option("--frame-rate", o->frame_rate_hz, "camera frame rate in Hz (default: the config's, 10)")->check(finite_in(0.5, 60.0));
    sub->add_option("--seed", o->seed, "random seed of the sensor noise and odometry drift (default 1)")
        ->check(non_negative_integer());
    sub->add_flag("--save-frames", o->save_frames, "also write every frame in the TUM layout (OUT/<method>/frames/)");
    sub->add_flag("--true-poses", o->true_poses, "map with the true camera poses instead of the tracker's (slam.track: false)");
    sub->add_flag("--describe", o->describe, "print the scene's objects and true boxes and exit");
    return sub;
  };
  c.run = [o](std::ostream& out, std::ostream& err) {
    if (!o->describe && o->out.empty()) {
      err << "opo sim: --out is required\n";
      return 2;
    }
    return run_sim(*o, out, err);
  };
  return c;
}

}  // namespace opo::apps
