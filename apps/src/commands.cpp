#include "commands.h"

#include <filesystem>
#include <ostream>

#include "opo/apps/cli.h"

namespace opo::apps {

std::vector<Command> all_commands() { return {make_fk_command(), make_project_command(), make_plan_command(),
          make_segment_command(), make_map_command(), make_sim_command()}; }

const char* const kOpoVersion = OPO_VERSION;

Result<std::string> preset_config_path(const std::string& name) {
  std::error_code ec;
  for (const std::filesystem::path& dir : {std::filesystem::path("config"), std::filesystem::path(OPO_CONFIG_DIR)}) {
    const std::filesystem::path p = dir / name;
    if (std::filesystem::is_regular_file(p, ec)) return p.string();
  }
  return Status::not_found("preset config '" + name + "' not found in ./config or " + OPO_CONFIG_DIR);
}

int report_error(std::ostream& err, const std::string& command, const Status& status) {
  err << "opo " << command << ": " << status.message() << "\n";
  return status.is_usage_error() ? kExitUsage : kExitFailure;
}

}  // namespace opo::apps
