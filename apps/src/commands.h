// Registry of `opo` sub-commands. Each command file defines one make_*_command().
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "opo/core/status.h"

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

std::vector<Command> all_commands();

// opo's version (CMake's project version), written into every config_used.yaml.
extern const char* const kOpoVersion;

// A named preset in config/: the working directory's config/ first, then the source tree's.
Result<std::string> preset_config_path(const std::string& name);

// Prints "opo CMD: message" and returns the exit code for the status (2 usage, 1 processing).
int report_error(std::ostream& err, const std::string& command, const Status& status);

}  // namespace opo::apps
