// Library chatter on stderr (OctoMap's "ERROR: ..." lines, and the like) captured while a
// library call runs, so it can go into opo's own message instead of preceding it.
#pragma once

#include <string>

namespace opo {

// Redirects the process's stderr (file descriptor 2) into a temporary file from construction to
// text() (or destruction), then restores it. Process-wide: use it around short, single-threaded
// library calls only.
class StderrCapture {
 public:
  StderrCapture();
  ~StderrCapture();
  StderrCapture(const StderrCapture&) = delete;
  StderrCapture& operator=(const StderrCapture&) = delete;
  // Ends the capture; what was written, trailing newlines removed, lines joined by "; ".
  std::string text();

 private:
  int saved_ = -1, file_ = -1;
  std::string text_;
};

}  // namespace opo
