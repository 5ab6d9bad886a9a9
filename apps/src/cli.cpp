#include "opo/apps/cli.h"

#include <filesystem>
#include <CLI/CLI.hpp>
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <vector>

#include "commands.h"
#include "opo/core/log.h"

namespace opo::apps {

namespace {
// Levenshtein distance (for suggesting a command).
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}
}  // namespace

int run_cli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  CLI::App app{"opo: object-level active SLAM for a mobile manipulator with a wrist RGB-D camera"};
  app.require_subcommand(1);
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "debug|info|warn|error|off (logs go to stderr)")
      ->capture_default_str();
  std::string data_dir;
  app.add_option("--data-dir", data_dir,
                 "opo's data folder (config/, robot/config/, datasets/); default: $OPO_DATA_DIR, the install's share/opo, the source tree");

  std::vector<Command> commands = all_commands();
  for (auto& c : commands) c.app = c.setup(app);

  // A mistyped command: say so, with the commands there are (CLI11 would say "A subcommand is
  // required").
  if (!args.empty() && !args[0].empty() && args[0][0] != '-') {
    bool known = false;
    std::string names, nearest;
    std::size_t nearest_distance = 3;  // suggest only close matches
    for (const auto& c : commands) {
      const std::string& name = c.app->get_name();
      known = known || name == args[0];
      names += (names.empty() ? "" : ", ") + name;
      if (const std::size_t d = edit_distance(name, args[0]); d < nearest_distance) {
        nearest_distance = d;
        nearest = name;
      }
    }
    if (!known) {
      err << "opo: unknown command '" << args[0] << "'" << (nearest.empty() ? "" : " (did you mean '" + nearest + "'?)")
          << "; the commands are " << names << " (run 'opo --help')\n";
      return kExitUsage;
    }
  }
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
  if (!data_dir.empty() && !std::filesystem::is_directory(std::filesystem::path(data_dir) / "config")) {
    err << "opo: --data-dir: '" << data_dir << "' has no config/ folder (expected config/, robot/config/, datasets/)\n";
    return kExitUsage;
  }
  set_data_dir(data_dir);  // empty: the default lookup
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
