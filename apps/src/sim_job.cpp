#include "sim_job.h"

#include <vector>

#include "commands.h"
#include "map_outputs.h"
#include "opo/core/io.h"
#include "opo/datasets/tum.h"
#include "sim_report.h"

namespace opo::apps {

namespace fs = std::filesystem;

Result<Scene> load_sim_scene(const std::string& name, const std::string& flag, std::string* source) {
  if (source) *source = name;
  if (auto generated = generated_scene(name)) {
    if (!*generated) return Status::invalid_argument(flag + ": " + generated->status().message());
    return parse_scene(**generated, name, data_dirs().datasets);
  }
  std::error_code ec;
  std::string path;
  if (fs::is_regular_file(name, ec)) {
    path = name;
  } else {
    for (const fs::path& dir : {fs::path("datasets"), fs::path(data_dirs().datasets)}) {
      const fs::path p = dir / "scenes" / (name + ".yaml");
      if (fs::is_regular_file(p, ec)) {
        path = p.string();
        break;
      }
    }
  }
  if (path.empty())
    return Status::invalid_argument(flag + ": '" + name +
                                    "' is neither a file, a bundled scene (bedroom, living_room, suv) nor generated:N");
  if (source) *source = path;
  return load_scene(path);
}

Result<SimConfig> load_sim_config(bool quick, const std::string& user_file) {
  // The simulated robot's tracking is a wheeled robot's with odometry, the rest the simulator's.
  auto preset = load_run_config("wheeled_robot.yaml", "");
  if (!preset) return preset;
  SimConfig c = *preset;
  std::vector<std::string> over = {"sim.yaml"};
  if (quick) over.push_back("sim_quick.yaml");
  for (const std::string& name : over) {
    auto q = find_preset(name);
    if (!q) return q.status();
    if (Status s = load_config_file(*q, &c); !s) return s;
  }
  if (!user_file.empty())
    if (Status s = load_config_file(user_file, &c); !s) return s;
  return c;
}

SimConfig sim_config_for(const SimConfig& base, PlanMethod method, std::uint64_t seed) {
  SimConfig c = base;
  c.active.method = method;
  c.sim.sensor.seed = seed;
  c.sim.executor.seed = seed + 6;
  return c;
}

std::string config_used_yaml(const SimConfig& config, const std::string& command, const std::string& scene) {
  return "# " + command + " " + std::string(kOpoVersion) + ": the configuration of this run (scene " + scene +
         "; opo sim --config reads it)\n" + config_to_yaml(config);
}

std::string fidelity_title_suffix(const std::string& fidelity) {
  return fidelity == "full" ? "" : " - FIDELITY " + fidelity + " (not for reporting)";
}

Status write_sim_run(const Scene& scene, const SimRun& run, const SimMetrics& m, const std::string& config_yaml,
                     const fs::path& dir) {
  const SimTrajectories tr = sim_trajectories(run);
  const std::vector<unsigned char> png =
      render_sim_png(scene, {&run}, scene.name + " - " + run.method + fidelity_title_suffix(run.fidelity));
  for (Status s : {write_file_atomic((dir / "metrics.json").string(), json::dump(sim_metrics_json(m, run))),
                   write_file_atomic((dir / "objects.json").string(), json::dump(object_map_json(*run.objects))),
                   write_file_atomic((dir / "trajectory.tum").string(),
                                     format_tum_trajectory(tr.t_s, tr.used, std::string("camera poses used for mapping (") +
                                                                              (run.true_poses ? "true" : "estimated") + ")")),
                   write_file_atomic((dir / "ground_truth.tum").string(),
                                     format_tum_trajectory(tr.t_s, tr.truth, "true camera poses (T_world_camera)")),
                   write_file_atomic((dir / "odometry.tum").string(),
                                     format_tum_trajectory(tr.t_s, tr.odometry, "odometry camera poses (chassis odometry + arm encoders)")),
                   write_file_atomic((dir / "frames.csv").string(), sim_frames_csv(run)),
                   write_file_atomic((dir / "config_used.yaml").string(), config_yaml),
                   write_file_atomic((dir / "map.png").string(), std::string(png.begin(), png.end())),
                   run.occupancy->write((dir / "octomap.bt").string())}) {
    if (!s) return s;
  }
  // Every plan the loop made: plans/target<k>_plan<a>.json (k: the round, a: 0 first, then replans).
  for (std::size_t k = 0; k < run.targets.size(); ++k) {
    const auto& plans = run.targets[k].plans_json;
    if (plans.empty()) continue;
    std::error_code ec;
    fs::create_directories(dir / "plans", ec);
    if (ec) return Status::io_error("cannot create " + (dir / "plans").string() + ": " + ec.message());
    for (std::size_t a = 0; a < plans.size(); ++a) {
      const std::string name = "target" + std::to_string(k + 1) + "_plan" + std::to_string(a) + ".json";
      if (Status s = write_file_atomic((dir / "plans" / name).string(), plans[a]); !s) return s;
    }
  }
  return Status::ok();
}

}  // namespace opo::apps
