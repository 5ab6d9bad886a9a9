#include "opo/core/output_set.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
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

// The watchdog: a shell in its own session (a signal to this process's group does not reach
// it), its stdin the read end of a pipe whose only write end this process holds (close-on-exec,
// so no other child inherits it). The read returns at end of file, which comes when that write
// end closes: at ~OutputSet, or when the kernel closes it because the process died. Then it
// removes what an unfinished set leaves; after a commit none of it exists, and a parent folder
// that holds the committed set is not empty, so rmdir keeps it. Arguments: the staging folder,
// the output folder, the parents begin() created (innermost first).
constexpr const char* kWatchdogScript =
    "while read -r _; do :; done\n"
    "if [ ! -e \"$2\" ] && [ -d \"$1.old\" ]; then mv -- \"$1.old\" \"$2\"; fi\n"
    "rm -rf -- \"$1\" \"$1.old\"\n"
    "shift 2\n"
    "for p; do rmdir -- \"$p\" 2>/dev/null || break; done\n";

// Spawns the watchdog; returns false (and leaves both out-values at -1) if it cannot.
bool spawn_watchdog(const std::string& staging, const std::string& dir, const std::vector<std::string>& parents,
                    int* write_fd, int* pid_out) {
  *write_fd = *pid_out = -1;
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) return false;
  posix_spawn_file_actions_t actions;
  posix_spawnattr_t attr;
  posix_spawn_file_actions_init(&actions);
  posix_spawnattr_init(&attr);
  posix_spawn_file_actions_adddup2(&actions, fds[0], 0);  // dup2 clears close-on-exec
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSID);
  std::vector<std::string> args = {"sh", "-c", kWatchdogScript, "opo-output-watchdog", staging, dir};
  args.insert(args.end(), parents.begin(), parents.end());
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  char path[] = "PATH=/usr/bin:/bin";  // rm, mv and rmdir, whatever the run's environment
  char* env[] = {path, nullptr};
  const int rc = ::posix_spawn(&pid, "/bin/sh", &actions, &attr, argv.data(), env);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  ::close(fds[0]);
  if (rc != 0) {
    ::close(fds[1]);
    return false;
  }
  *write_fd = fds[1];
  *pid_out = pid;
  return true;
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
  spawn_watchdog(set->staging_, set->dir_, set->created_parents_, &set->watchdog_fd_, &set->watchdog_pid_);
  if (Status s = set->write(kMarker, "opo output set: the next run with this --out replaces this folder whole\n"); !s)
    return s;
  return set;
}

OutputSet::~OutputSet() {
  if (!committed_ && !staging_.empty()) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
    for (const std::string& p : created_parents_) fs::remove(p, ec);  // only while empty
  }
  if (watchdog_fd_ >= 0) {
    ::close(watchdog_fd_);  // the watchdog finds nothing left to remove, and ends
    int status = 0;
    while (::waitpid(watchdog_pid_, &status, 0) < 0 && errno == EINTR) {
    }
  }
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
