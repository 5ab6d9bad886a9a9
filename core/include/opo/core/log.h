// Logging facade: everything goes to stderr (stdout is kept for command output such as JSON).
// The backend (spdlog) stays inside log.cpp.
#pragma once

#include <sstream>
#include <string>
#include <string_view>

namespace opo::log {

enum class Level { kDebug, kInfo, kWarn, kError, kOff };

void set_level(Level level);
Level level();
// Parses "debug|info|warn|error|off"; returns false on an unknown name.
bool parse_level(std::string_view name, Level* out);

void debug(std::string_view msg);
void info(std::string_view msg);
void warn(std::string_view msg);
void error(std::string_view msg);

// Concatenates streamable values: log::info(log::cat("frame ", i, "/", n)).
template <typename... Args>
std::string cat(const Args&... args) {
  std::ostringstream os;
  (os << ... << args);
  return os.str();
}

}  // namespace opo::log
