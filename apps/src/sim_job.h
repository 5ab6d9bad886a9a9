// One simulator run as `opo sim` and `opo eval` both make it: the scene by name, the config of a
// (method, seed), and the run's output folder.
#pragma once

#include <filesystem>
#include <string>

#include "opo/core/status.h"
#include "opo/eval/sim_metrics.h"
#include "opo/sim/closed_loop.h"
#include "opo/sim/scene.h"

namespace opo::apps {

// A scene file, a bundled scene's name (datasets/scenes/NAME.yaml) or generated:N (in memory).
// `flag` names the option in errors. *source, when given, receives the file read or the name.
Result<Scene> load_sim_scene(const std::string& name, const std::string& flag, std::string* source = nullptr);

// The simulator's preset (config/wheeled_robot.yaml's tracking, then config/sim.yaml), the quick
// preset over it when `quick` (config/sim_quick.yaml), then the user's file (when not empty).
Result<SimConfig> load_sim_config(bool quick, const std::string& user_file);

// `base` for one method and seed: the sensor noise's and the odometry drift's random streams
// follow the seed (opo sim --seed N and opo eval's seed N give the same run).
SimConfig sim_config_for(const SimConfig& base, PlanMethod method, std::uint64_t seed);

// config_used.yaml's text: a comment naming the command and scene, then every key.
std::string config_used_yaml(const SimConfig& config, const std::string& command, const std::string& scene);

// " - FIDELITY quick (not for reporting)" for a reduced fidelity, "" for the full one: figure titles.
std::string fidelity_title_suffix(const std::string& fidelity);

// A method's folder: metrics.json, objects.json, trajectory.tum, ground_truth.tum, odometry.tum,
// frames.csv, config_used.yaml, map.png, octomap.bt.
Status write_sim_run(const Scene& scene, const SimRun& run, const SimMetrics& metrics, const std::string& config_yaml,
                     const std::filesystem::path& dir);

}  // namespace opo::apps
