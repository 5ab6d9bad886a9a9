// File helpers: atomic writes (temp file + rename) so a crash never leaves half a result.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "opo/core/status.h"

namespace opo {

// Writes content to path via "<path>.tmp.<pid>" and rename(2). The directory must exist.
Status write_file_atomic(const std::string& path, const std::string& content);

// Moves a finished temporary file into place (rename(2)); on failure removes it and says why.
// For writers that need their own file name (PCD, PLY, OctoMap): write to tmp, then call this.
Status commit_temp_file(const std::string& tmp, const std::string& path);

// The largest text file opo reads whole (configs, robot and scene YAML, JSON): 32 MiB.
constexpr std::uintmax_t kMaxTextFileBytes = 32u << 20;

// Whole file as a string; a file over max_bytes is refused before it is read.
Result<std::string> read_text_file(const std::string& path, std::uintmax_t max_bytes = kMaxTextFileBytes);

// Creates the directory (and parents) if missing; fails with a clear message when it is not
// writable or a file of that name exists.
Status ensure_output_directory(const std::string& dir);

// Strictly parses whitespace-separated finite numbers ("1 2.5 -3"). `what` names the input in
// error messages ("--joints"). With expected_count >= 0 the count must match.
Result<std::vector<double>> parse_number_list(const std::string& text, const std::string& what,
                                              int expected_count = -1);

// Formats a double with the shortest representation that round-trips ("0.1", "1e-07").
std::string format_double(double v);

}  // namespace opo

namespace opo {
// Process setup for opo's programs: keeps freed large blocks in the heap instead of returning
// them to the OS, so the solver's per-iteration matrices do not page-fault on every allocation
// (bench_planner shows the effect). Call once from main(); safe to call repeatedly.
void configure_process_allocator();
}  // namespace opo
