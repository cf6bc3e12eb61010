// Closes stderr around a library's calls (restored on every path): see
// the class comment. For the volume loaders (volume_io.cpp, volume_header.cpp).
#pragma once

#include <cstdio>

#include <fcntl.h>
#include <unistd.h>

namespace pwsim {

// nifticlib writes "** ERROR: ..." lines to stderr whatever its debug
// level; pwsim reports one line of its own, so stderr is closed around its
// calls (restored on every path).
class QuietStderr {
public:
  QuietStderr() {
    std::fflush(stderr);
    saved_ = dup(2);
    const int null = open("/dev/null", O_WRONLY);
    if (null >= 0) {
      dup2(null, 2);
      close(null);
    }
  }
  ~QuietStderr() {
    std::fflush(stderr);
    if (saved_ >= 0) {
      dup2(saved_, 2);
      close(saved_);
    }
  }
  QuietStderr(const QuietStderr&) = delete;
  QuietStderr& operator=(const QuietStderr&) = delete;

private:
  int saved_ = -1;
};

} // namespace pwsim
