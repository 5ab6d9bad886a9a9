// All-or-nothing output folders: a command's whole output set appears at once, or not at all.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "opo/core/status.h"

namespace opo {

// Files are written into a hidden staging folder beside the output folder
// ("<parent>/.<name>.staging.<pid>"); commit() puts the whole set in place. An existing folder
// is swapped with it atomically (renameat2 RENAME_EXCHANGE) and the old set then removed, so a
// reader (or a SIGKILL) sees the previous set or the complete new one. Without a commit (a
// failed run) the destructor removes the staging folder and any parent folder begin() created:
// the output folder is as it was. A run killed outright (SIGKILL, which no handler sees) is
// cleaned up by a watchdog: begin() spawns a small process in its own session that waits on a
// pipe only this process writes to; when the pipe closes (this process ended, however), it
// removes what an unfinished set leaves (the staging folder, an old set moved aside, the parents
// begin() created while still empty). If no watchdog can be spawned, the next OutputSet for the
// same folder removes a dead run's staging folder. Every set holds a marker file (".opo_output"); an
// existing folder is replaced only when it holds one (or an older run's config_used.yaml) or is
// empty, so a mistyped --out never wipes someone's files.
class OutputSet {
 public:
  // Checks that `dir` can be put in place (not a file; its parent creatable and writable) and
  // creates the staging folder. Nothing visible is created but missing parents.
  static Result<std::unique_ptr<OutputSet>> begin(const std::string& dir);
  ~OutputSet();
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;

  const std::string& dir() const { return dir_; }
  // The staging folder itself, for writers that take a folder.
  const std::string& staging() const { return staging_; }
  // Where to write `name` (relative, may contain subfolders created on demand).
  std::string path(const std::string& name) const;
  // Writes one file of the set.
  Status write(const std::string& name, const std::string& content) const;
  // Puts the set in place, replacing an existing folder whole.
  Status commit();

 private:
  OutputSet() = default;
  std::string dir_, staging_;
  std::vector<std::string> created_parents_;  // innermost first
  bool committed_ = false;
  int watchdog_fd_ = -1;  // write end of the watchdog's pipe
  int watchdog_pid_ = -1;
};

}  // namespace opo
