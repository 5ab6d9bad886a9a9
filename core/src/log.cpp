#include "opo/core/log.h"

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <memory>

namespace opo::log {
namespace {

Level g_level = Level::kInfo;

spdlog::logger& logger() {
  static std::shared_ptr<spdlog::logger> instance = [] {
    auto l = std::make_shared<spdlog::logger>("opo",
                                              std::make_shared<spdlog::sinks::stderr_sink_mt>());
    l->set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
    l->set_level(spdlog::level::trace);
    return l;
  }();
  return *instance;
}

bool enabled(Level l) { return static_cast<int>(l) >= static_cast<int>(g_level); }

}  // namespace

void set_level(Level l) { g_level = l; }
Level level() { return g_level; }

bool parse_level(std::string_view name, Level* out) {
  if (name == "debug") *out = Level::kDebug;
  else if (name == "info") *out = Level::kInfo;
  else if (name == "warn") *out = Level::kWarn;
  else if (name == "error") *out = Level::kError;
  else if (name == "off") *out = Level::kOff;
  else return false;
  return true;
}

void debug(std::string_view m) { if (enabled(Level::kDebug)) logger().debug("{}", m); }
void info(std::string_view m) { if (enabled(Level::kInfo)) logger().info("{}", m); }
void warn(std::string_view m) { if (enabled(Level::kWarn)) logger().warn("{}", m); }
void error(std::string_view m) { if (enabled(Level::kError)) logger().error("{}", m); }

}  // namespace opo::log
