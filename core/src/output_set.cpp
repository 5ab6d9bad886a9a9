#include "opo/core/output_set.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "opo/core/io.h"

namespace opo {

namespace fs = std::filesystem;

namespace {

constexpr const char* kMarker = ".opo_output";

std::string staging_prefix(const fs::path& dir) { return "." + dir.filename().string() + ".staging."; }

// Staging folders of runs that no longer exist (killed before their commit).
void remove_stale_staging(const fs::path& dir) {
  std::error_code ec;
  const std::string prefix = staging_prefix(dir);
  for (const auto& e : fs::directory_iterator(dir.parent_path(), ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string pid_text = name.substr(prefix.size());
    char* end = nullptr;
    const long pid = std::strtol(pid_text.c_str(), &end, 10);
    if (pid_text.empty() || *end != '\0' || pid <= 0) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // still running
    fs::remove_all(e.path(), ec);
  }
}

}  // namespace

Result<std::unique_ptr<OutputSet>> OutputSet::begin(const std::string& dir_text) {
  if (dir_text.empty()) return Status::invalid_argument("the output folder is empty");
  fs::path dir = fs::path(dir_text).lexically_normal();
  if (dir.filename().empty()) dir = dir.parent_path();  // "out/" -> "out"
  if (dir.filename().empty() || dir.filename() == "." || dir.filename() == "..")
    return Status::invalid_argument("output folder '" + dir_text + "' does not name a folder");
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    return Status::invalid_argument("output path '" + dir_text + "' exists and is not a directory");
  std::unique_ptr<OutputSet> set(new OutputSet());
  set->dir_ = dir.string();
  fs::path parent = dir.parent_path();
  if (parent.empty()) parent = ".";
  for (fs::path p = parent; !p.empty() && !fs::exists(p, ec); p = p.parent_path())
    set->created_parents_.push_back(p.string());
  fs::create_directories(parent, ec);
  if (ec) return Status::io_error("cannot create the folder '" + parent.string() + "' for '" + dir_text + "': " + ec.message());
  if (::access(parent.c_str(), W_OK) != 0)
    return Status::io_error("cannot write output folder '" + dir_text + "': '" + parent.string() + "' is not writable");
  if (fs::exists(dir, ec)) {
    if (::access(dir.c_str(), W_OK) != 0) return Status::io_error("output folder '" + dir_text + "' is not writable");
    // Replacing a folder whole is only safe for a previous run's output (or an empty folder).
    const bool empty = fs::is_empty(dir, ec);
    if (!empty && !fs::exists(dir / kMarker, ec) && !fs::exists(dir / "config_used.yaml", ec))
      return Status::invalid_argument("output folder '" + dir_text + "' holds files that are not an opo run's (no " +
                                      std::string(kMarker) + "); opo replaces its output folder whole: give a new or empty folder");
  }
  remove_stale_staging(dir);
  set->staging_ = (parent / (staging_prefix(dir) + std::to_string(::getpid()))).string();
  fs::remove_all(set->staging_, ec);
  if (!fs::create_directory(set->staging_, ec) || ec)
    return Status::io_error("cannot write output folder '" + dir_text + "': its staging folder '" + set->staging_ +
                            "' cannot be created: " + ec.message());
  if (Status s = set->write(kMarker, "opo output set: the next run with this --out replaces this folder whole\n"); !s)
    return s;
  return set;
}

OutputSet::~OutputSet() {
  if (committed_ || staging_.empty()) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
  for (const std::string& p : created_parents_) fs::remove(p, ec);  // only while empty
}

std::string OutputSet::path(const std::string& name) const {
  const fs::path p = fs::path(staging_) / name;
  std::error_code ec;
  fs::create_directories(p.parent_path(), ec);
  return p.string();
}

Status OutputSet::write(const std::string& name, const std::string& content) const {
  return write_file_atomic(path(name), content);
}

Status OutputSet::commit() {
  if (committed_) return Status::ok();
  std::error_code ec;
  if (!fs::exists(dir_, ec)) {
    if (std::rename(staging_.c_str(), dir_.c_str()) != 0)
      return Status::io_error("cannot put '" + dir_ + "' in place: " + std::strerror(errno));
  } else if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, dir_.c_str(), RENAME_EXCHANGE) == 0) {
    fs::remove_all(staging_, ec);  // now the previous set
  } else {
    // A file system without the exchange: move the old set aside, then the new one in (a
    // SIGKILL between the two renames leaves both hidden beside the missing folder).
    const std::string old = staging_ + ".old";
    if (std::rename(dir_.c_str(), old.c_str()) != 0)
      return Status::io_error("cannot replace '" + dir_ + "': " + std::strerror(errno));
    if (std::rename(staging_.c_str(), dir_.c_str()) != 0) {
      const std::string why = std::strerror(errno);
      std::rename(old.c_str(), dir_.c_str());
      return Status::io_error("cannot put '" + dir_ + "' in place: " + why);
    }
    fs::remove_all(old, ec);
  }
  committed_ = true;
  return Status::ok();
}

}  // namespace opo
