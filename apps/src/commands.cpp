#include "commands.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "opo/apps/cli.h"
#include "opo/core/io.h"
#include "opo/core/log.h"
#include "opo/datasets/rosbag.h"
#include "opo/sim/scene_generator.h"

namespace opo::apps {

std::vector<Command> all_commands() { return {make_fk_command(), make_project_command(), make_plan_command(),
          make_segment_command(), make_map_command(), make_run_command(), make_sim_command(), make_scene_command(), make_eval_command()}; }

const char* const kOpoVersion = OPO_VERSION;

namespace {
std::optional<double> finite_number(const std::string& text) {
  double v = 0.0;
  std::size_t used = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  if (used != text.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}
// A finite number for which `ok` holds; the message says "expected <want>".
CLI::Validator finite_where(std::function<bool(double)> ok, const std::string& want, const std::string& name) {
  return CLI::Validator(
      [ok = std::move(ok), want](std::string& text) -> std::string {
        const std::optional<double> v = finite_number(text);
        return v && ok(*v) ? std::string() : "expected " + want + ", got '" + text + "'";
      },
      name);
}
}  // namespace

CLI::Validator finite_in(double lo, double hi) {
  std::ostringstream range;
  range << "[" << lo << ", " << hi << "]";
  return finite_where([lo, hi](double v) { return v >= lo && v <= hi; }, "a finite number in " + range.str(),
                      "FLOAT in " + range.str());
}

CLI::Validator finite_positive() {
  return finite_where([](double v) { return v > 0; }, "a finite number > 0", "FLOAT > 0");
}

CLI::Validator non_negative_integer() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const bool digits = !text.empty() && text.size() <= 19 && text.find_first_not_of("0123456789") == std::string::npos;
        return digits ? std::string() : "expected a whole number >= 0 (at most 19 digits), got '" + text + "'";
      },
      "UINT");
}

namespace {
std::optional<std::string>& data_dir_flag() {
  static std::optional<std::string> dir;
  return dir;
}

DataDirs layout_of(const std::filesystem::path& root, const std::string& from) {
  return {(root / "config").string(), (root / "robot" / "config").string(), (root / "datasets").string(), from};
}
}  // namespace

void set_data_dir(const std::string& dir) {
  if (dir.empty()) data_dir_flag().reset();
  else data_dir_flag() = dir;
}

const DataDirs& data_dirs() {
  static DataDirs dirs;
  static std::optional<std::string> resolved_for;
  const std::string key = data_dir_flag().value_or("");
  if (resolved_for && *resolved_for == key) return dirs;
  resolved_for = key;
  namespace fs = std::filesystem;
  std::error_code ec;
  if (data_dir_flag()) {
    dirs = layout_of(*data_dir_flag(), "--data-dir");
  } else if (const char* env = std::getenv("OPO_DATA_DIR"); env && *env) {
    dirs = layout_of(env, "OPO_DATA_DIR");
  } else if (const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
             !ec && fs::is_directory(exe.parent_path().parent_path() / "share" / "opo" / "config", ec)) {
    dirs = layout_of(exe.parent_path().parent_path() / "share" / "opo", "install");
  } else {
    dirs = {OPO_CONFIG_DIR, OPO_ROBOT_CONFIG_DIR, OPO_DEFAULT_DATASETS_DIR, "source tree"};  // the same layout
  }
  log::debug("data from " + dirs.from + ": " + dirs.config + ", " + dirs.robots + ", " + dirs.datasets);
  return dirs;
}

std::string default_robot_yaml() { return data_dirs().robots + "/wam_diffdrive.yaml"; }

Result<std::string> find_preset(const std::string& preset) {
  std::error_code ec;
  for (const std::filesystem::path& dir : {std::filesystem::path("config"), std::filesystem::path(data_dirs().config)}) {
    const std::filesystem::path p = dir / preset;
    if (std::filesystem::is_regular_file(p, ec)) return p.string();
  }
  return Status::not_found("preset config '" + preset + "' not found in ./config or " + data_dirs().config + " (data from " +
                           data_dirs().from + ")");
}

Result<SimConfig> load_run_config(const std::string& preset, const std::string& user_file) {
  auto preset_path = find_preset(preset);
  if (!preset_path) return preset_path.status();
  SimConfig c;
  for (const std::string& file : {*preset_path, user_file}) {
    if (file.empty()) continue;
    if (Status s = load_config_file(file, &c); !s) return s;
  }
  return c;
}

std::optional<Result<std::string>> generated_scene(const std::string& name) {
  const std::string prefix = "generated:";
  if (name.rfind(prefix, 0) != 0) return std::nullopt;
  const std::string n = name.substr(prefix.size());
  if (n.empty() || n.find_first_not_of("0123456789") != std::string::npos || n.size() > 18)
    return Result<std::string>(Status::invalid_argument("--scene: expected generated:N with a seed N >= 0, got '" + name + "'"));
  return generate_scene(std::stoull(n), SceneGeneratorConfig());
}

Result<std::string> generate_scene(std::uint64_t seed, const SceneGeneratorConfig& config) {
  return generate_scene_yaml(seed, config, data_dirs().datasets, default_robot_yaml());
}

Result<TumOptions> recording_options(const std::string& intrinsics, double depth_scale) {
  TumOptions topt;
  if (!intrinsics.empty()) {
    auto k = parse_number_list(intrinsics, "--intrinsics (fx fy cx cy)", 4);
    if (!k) return k.status();
    topt.intrinsics = PinholeCamera{(*k)[0], (*k)[1], (*k)[2], (*k)[3], 640, 480};
    if (Status s = topt.intrinsics->validate(); !s) return Status::invalid_argument("--intrinsics: " + s.message());
  }
  if (depth_scale != 0.0) topt.depth_scale = depth_scale;
  return topt;
}

Status require_mapped(const TumDataset& ds, const SlamCounters& c) {
  if (c.mapped > 0) return Status::ok();
  return Status::internal(log::cat("nothing was mapped: none of the ", ds.frames.size(), " frames got a pose (", c.without_pose,
                                   " without one, ", c.fallbacks, " tracking fallbacks); no output written"));
}

void add_bag_flags(CLI::App* sub, BagTopics* t) {
  sub->add_option("--depth-topic", t->depth, "ROS bag: the depth image topic (default: the Image topic named *depth*)");
  sub->add_option("--color-topic", t->color, "ROS bag: the colour image topic (default: the other Image topic)");
  sub->add_option("--camera-info-topic", t->camera_info, "ROS bag: the CameraInfo topic (default: the colour topic's)");
}

namespace {
// A temporary folder, removed with everything in it when the last owner lets go.
struct ScratchDir {
  std::filesystem::path dir;
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};
}  // namespace

Result<TumDataset> open_recording(const std::string& path, const TumOptions& options, const BagTopics& topics,
                                  std::shared_ptr<void>* scratch) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const bool bag = fs::is_regular_file(path, ec) && fs::path(path).extension() == ".bag";
  if (!bag) {
    if (!topics.depth.empty() || !topics.color.empty() || !topics.camera_info.empty())
      return Status::invalid_argument("--depth-topic, --color-topic and --camera-info-topic are for a ROS bag (.bag); '" +
                                      path + "' is not one");
    return open_dataset(path, options);
  }
  std::string pattern = (fs::temp_directory_path(ec) / "opo_bag_XXXXXX").string();
  if (!mkdtemp(pattern.data())) return Status::io_error("cannot create a temporary folder for '" + path + "'");
  auto dir = std::make_shared<ScratchDir>();
  dir->dir = pattern;
  BagOptions bo;
  bo.depth_topic = topics.depth;
  bo.color_topic = topics.color;
  bo.camera_info_topic = topics.camera_info;
  bo.intrinsics = options.intrinsics;
  log::info("reading the ROS bag " + path);
  auto sum = bag_to_tum(path, (dir->dir / "frames").string(), bo);
  if (!sum) return sum.status();
  log::info(log::cat("  ", sum->frames, " frames from ", sum->depth_topic, " (", sum->depth_messages, ") and ",
                     sum->color_topic, " (", sum->color_messages, ")",
                     sum->camera_info_topic.empty() ? "" : ", intrinsics from " + sum->camera_info_topic,
                     sum->unpaired_depth ? log::cat(", ", sum->unpaired_depth, " depth images without colour") : ""));
  TumOptions topt = options;
  topt.intrinsics.reset();  // the extracted camera.yaml holds them
  topt.depth_scale.reset();
  auto ds = open_tum_dataset((dir->dir / "frames").string(), topt);
  if (!ds) return ds.status();
  TumDataset out = *ds;
  out.root = path;
  *scratch = dir;
  return out;
}

int report_error(std::ostream& err, const std::string& command, const Status& status) {
  err << "opo " << command << ": " << status.message() << "\n";
  return status.is_usage_error() ? kExitUsage : kExitFailure;
}

}  // namespace opo::apps
