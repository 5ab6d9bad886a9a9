// opo scene generate: a generated scene as a YAML file, to inspect, edit and replay.
#include <filesystem>
#include <memory>
#include <ostream>

#include "commands.h"
#include "opo/core/io.h"
#include "opo/sim/scene_generator.h"

namespace opo::apps {
namespace {

struct SceneOptions {
  std::uint64_t seed = 1;
  std::string config, out;
};

int run_generate(const SceneOptions& o, std::ostream& out, std::ostream& err) {
  const char* cmd = "scene generate";
  SceneGeneratorConfig cfg;
  if (!o.config.empty()) {
    if (Status s = load_generator_config(o.config, &cfg); !s) return report_error(err, cmd, s);
  }
  auto yaml = generate_scene(o.seed, cfg);
  if (!yaml) return report_error(err, cmd, yaml.status());
  const std::filesystem::path parent = std::filesystem::path(o.out).parent_path();
  std::error_code ec;
  if (!parent.empty()) std::filesystem::create_directories(parent, ec);
  if (ec) return report_error(err, cmd, Status::io_error("cannot create '" + parent.string() + "': " + ec.message()));
  if (Status s = write_file_atomic(o.out, *yaml); !s) return report_error(err, cmd, s);
  out << "wrote " << o.out << " (scene generated_" << o.seed << "; opo sim --scene " << o.out << " runs it)\n";
  return 0;
}

}  // namespace

Command make_scene_command() {
  auto o = std::make_shared<SceneOptions>();
  Command c;
  c.setup = [o](CLI::App& app) {
    CLI::App* sub = app.add_subcommand("scene", "Simulator scenes");
    CLI::App* gen = sub->add_subcommand("generate", "Generate a valid scene from a seed (rooms at any angle, L-shapes, furniture clusters)");
    gen->add_option("--seed", o->seed, "the scene's seed (the same seed gives the same file)")
        ->required()
        ->check(non_negative_integer());
    gen->add_option("--config", o->config, "generator YAML: min_side_m, max_side_m, l_shape_probability, min_clusters, "
                                           "max_clusters, scale_jitter, max_attempts");
    gen->add_option("--out", o->out, "the scene YAML to write")->required();
    sub->require_subcommand(1);
    return sub;
  };
  c.run = [o](std::ostream& out, std::ostream& err) { return run_generate(*o, out, err); };
  return c;
}

}  // namespace opo::apps
