#include "opo/core/stderr_capture.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>

namespace opo {

StderrCapture::StderrCapture() {
  std::fflush(stderr);
  std::cerr.flush();
  char name[] = "/tmp/opo_stderr_XXXXXX";
  file_ = ::mkstemp(name);
  if (file_ < 0) return;  // no capture: the chatter stays visible, nothing is lost
  ::unlink(name);
  saved_ = ::dup(2);
  if (saved_ < 0 || ::dup2(file_, 2) < 0) {
    if (saved_ >= 0) ::close(saved_);
    ::close(file_);
    saved_ = file_ = -1;
  }
}

std::string StderrCapture::text() {
  if (file_ < 0) return text_;
  std::fflush(stderr);
  std::cerr.flush();
  ::dup2(saved_, 2);
  ::close(saved_);
  std::string raw;
  ::lseek(file_, 0, SEEK_SET);
  char buf[4096];
  for (ssize_t n; (n = ::read(file_, buf, sizeof buf)) > 0 && raw.size() < 65536;) raw.append(buf, static_cast<std::size_t>(n));
  ::close(file_);
  saved_ = file_ = -1;
  std::string line;
  for (char c : raw + "\n") {
    if (c != '\n') {
      line += c;
      continue;
    }
    if (line.empty()) continue;
    text_ += (text_.empty() ? "" : "; ") + line;
    line.clear();
  }
  return text_;
}

StderrCapture::~StderrCapture() { text(); }

}  // namespace opo
