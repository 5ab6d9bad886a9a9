// Registry of `opo` sub-commands. Each command file defines one make_*_command().
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "opo/core/status.h"
#include "opo/datasets/tum.h"
#include "opo/sim/closed_loop.h"
#include "opo/sim/scene_generator.h"

namespace opo::apps {

struct Command {
  CLI::App* app = nullptr;
  std::function<CLI::App*(CLI::App&)> setup;  // adds the sub-command and its flags
  std::function<int(std::ostream&, std::ostream&)> run;
};

Command make_fk_command();
Command make_project_command();
Command make_plan_command();
Command make_segment_command();
Command make_map_command();
Command make_sim_command();
Command make_scene_command();
Command make_eval_command();
Command make_run_command();

std::vector<Command> all_commands();

// Flag checks with short messages: a finite number in [lo, hi] (NaN and inf rejected, which
// CLI11's ranges let through), a finite number > 0, and a whole number >= 0 (CLI11 reads "-1"
// into an unsigned as its wrap-around).
CLI::Validator finite_in(double lo, double hi);
CLI::Validator finite_positive();
CLI::Validator non_negative_integer();

// opo's version (CMake's project version), written into every config_used.yaml.
extern const char* const kOpoVersion;

// Where opo's data is found at run time (presets, robot files, bundled datasets and scenes):
// --data-dir, else $OPO_DATA_DIR, else the installed share/opo next to the binary
// (<prefix>/bin/../share/opo), else the source tree this binary was built from. A data folder
// has the source tree's layout: config/, robot/config/ and datasets/ (scene files name their
// robot file relative to it).
struct DataDirs {
  std::string config, robots, datasets;
  std::string from;  // "--data-dir", "OPO_DATA_DIR", "install" or "source tree"
};
const DataDirs& data_dirs();
void set_data_dir(const std::string& dir);  // the --data-dir flag; empty: the default lookup
std::string default_robot_yaml();          // robot/config/wam_diffdrive.yaml

// A preset's path: ./config/NAME, then the data folder's config/NAME.
Result<std::string> find_preset(const std::string& preset);
// The configuration of a run: the named preset of config/ (the working directory's config/
// first, then the source tree's), then the user's file over it (when not empty).
Result<SimConfig> load_run_config(const std::string& preset, const std::string& user_file);

// A generated scene's YAML with the bundled meshes and robot.
Result<std::string> generate_scene(std::uint64_t seed, const SceneGeneratorConfig& config);
// "generated:N" -> the scene of seed N with the generator's defaults; nullopt when `name` is not
// of that form.
std::optional<Result<std::string>> generated_scene(const std::string& name);

// The recording flags --intrinsics "fx fy cx cy" (empty: none) and --depth-scale (0: none) as
// reader options.
Result<TumOptions> recording_options(const std::string& intrinsics, double depth_scale);
// A mapped recording where no frame got a pose: the error that says so (ok otherwise).
Status require_mapped(const TumDataset& dataset, const SlamCounters& counters);

// Where a recording's images are in a ROS 1 bag (empty: chosen from the bag, rosbag.h).
struct BagTopics {
  std::string depth, color, camera_info;
};
// --depth-topic, --color-topic, --camera-info-topic.
void add_bag_flags(CLI::App* sub, BagTopics* topics);
// A recording: a TUM-layout folder, or a ROS 1 bag (a file ending in .bag), written out into a
// temporary TUM folder that lives until *scratch is released. --intrinsics (options.intrinsics)
// replaces the bag's camera info.
Result<TumDataset> open_recording(const std::string& path, const TumOptions& options, const BagTopics& topics,
                                  std::shared_ptr<void>* scratch);

// Prints "opo CMD: message" and returns the exit code for the status (2 usage, 1 processing).
int report_error(std::ostream& err, const std::string& command, const Status& status);

}  // namespace opo::apps
