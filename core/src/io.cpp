#include "opo/core/io.h"

#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace opo {

namespace fs = std::filesystem;

Status write_file_atomic(const std::string& path, const std::string& content) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) {
      return Status::io_error("cannot open '" + tmp + "' for writing: " + std::strerror(errno));
    }
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      return Status::io_error("writing '" + tmp + "' failed (disk full?)");
    }
  }
  return commit_temp_file(tmp, path);
}

Status commit_temp_file(const std::string& tmp, const std::string& path) {
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    return Status::io_error("cannot rename '" + tmp + "' to '" + path + "': " + why);
  }
  return Status::ok();
}

Result<std::string> read_text_file(const std::string& path, std::uintmax_t max_bytes) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return Status::not_found("file '" + path + "' does not exist");
  if (fs::is_directory(path, ec)) return Status::invalid_argument("'" + path + "' is a directory");
  if (const std::uintmax_t size = fs::file_size(path, ec); !ec && size > max_bytes)
    return Status::invalid_argument("file '" + path + "' is " + std::to_string(size >> 20) + " MiB; opo reads text files of at most " +
                                    std::to_string(max_bytes >> 20) + " MiB");
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::io_error("cannot open '" + path + "': " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Status ensure_output_directory(const std::string& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    return Status::invalid_argument("output path '" + dir + "' exists and is not a directory");
  }
  fs::create_directories(dir, ec);
  if (ec) return Status::io_error("cannot create output folder '" + dir + "': " + ec.message());
  if (::access(dir.c_str(), W_OK) != 0) {
    return Status::io_error("output folder '" + dir + "' is not writable");
  }
  return Status::ok();
}

Result<std::vector<double>> parse_number_list(const std::string& text, const std::string& what,
                                              int expected_count) {
  std::vector<double> values;
  std::istringstream in(text);
  std::string token;
  while (in >> token) {
    // Accept commas as separators too ("1, 2, 3").
    std::string t = token;
    if (!t.empty() && t.back() == ',') t.pop_back();
    if (t.empty()) continue;
    const char* first = t.c_str();
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(first, &end);
    if (end == first || *end != '\0') {
      return Status::invalid_argument(what + ": value " + std::to_string(values.size() + 1) +
                                      " '" + token + "' is not a number");
    }
    if (!std::isfinite(v)) {
      return Status::invalid_argument(what + ": value " + std::to_string(values.size() + 1) +
                                      " '" + token + "' is not a finite number");
    }
    values.push_back(v);
  }
  if (expected_count >= 0 && static_cast<int>(values.size()) != expected_count) {
    return Status::invalid_argument(what + ": expected " + std::to_string(expected_count) +
                                    " numbers, got " + std::to_string(values.size()));
  }
  return values;
}

std::string format_double(double v) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, res.ptr);
}

}  // namespace opo

#include <malloc.h>

namespace opo {
void configure_process_allocator() {
  mallopt(M_MMAP_THRESHOLD, 256 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, 512 * 1024 * 1024);
}
}  // namespace opo
