// The `opo` command line as a library function, so tests can run commands in-process.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace opo::apps {

// Exit codes of every command.
constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;  // processing failed
constexpr int kExitUsage = 2;    // bad flags or config

// args excludes the program name: {"fk", "--joints", "0 0 0 0 0 0 0"}.
int run_cli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

}  // namespace opo::apps
