#include "commands.h"

#include <ostream>

#include "opo/apps/cli.h"

namespace opo::apps {

std::vector<Command> all_commands() { return {make_fk_command(), make_project_command(), make_plan_command(),
          make_segment_command(), make_map_command(), make_sim_command()}; }

int report_error(std::ostream& err, const std::string& command, const Status& status) {
  err << "opo " << command << ": " << status.message() << "\n";
  return status.is_usage_error() ? kExitUsage : kExitFailure;
}

}  // namespace opo::apps
