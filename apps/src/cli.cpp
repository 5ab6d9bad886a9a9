#include "opo/apps/cli.h"

#include <CLI/CLI.hpp>
#include <iostream>
#include <sstream>

#include "commands.h"
#include "opo/core/log.h"

namespace opo::apps {

int run_cli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  CLI::App app{"opo: object-level active SLAM for a mobile manipulator with a wrist RGB-D camera"};
  app.require_subcommand(1);
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "debug|info|warn|error|off (logs go to stderr)")
      ->capture_default_str();

  std::vector<Command> commands = all_commands();
  for (auto& c : commands) c.app = c.setup(app);

  std::vector<std::string> reversed(args.rbegin(), args.rend());
  try {
    app.parse(reversed);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e, out, err);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e, out, err);
  } catch (const CLI::ParseError& e) {
    err << "opo: " << e.what() << " (run 'opo --help' or 'opo COMMAND --help')\n";
    return kExitUsage;
  }
  log::Level level;
  if (!log::parse_level(log_level, &level)) {
    err << "opo: --log-level: unknown level '" << log_level << "' (debug|info|warn|error|off)\n";
    return kExitUsage;
  }
  log::set_level(level);
  for (auto& c : commands) {
    if (c.app->parsed()) {
      try {
        return c.run(out, err);
      } catch (const std::exception& e) {
        err << "opo " << c.app->get_name() << ": internal error: " << e.what() << "\n";
        return kExitFailure;
      }
    }
  }
  err << "opo: no command given\n";
  return kExitUsage;
}

}  // namespace opo::apps
