// Progress on long work: one line on stderr, rewritten in place ("tables:
// 3 of 21 frames, 4.2 s"), only when stderr is a terminal; nothing
// otherwise, so logs and pipes stay clean.
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

#include <unistd.h>

namespace pwsim::cli {

class Progress {
public:
  Progress(std::string what, std::string unit, uint64_t total)
      : what_(std::move(what)), unit_(std::move(unit)), total_(total), on_(isatty(STDERR_FILENO) == 1),
        t0_(std::chrono::steady_clock::now()) {}
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  ~Progress() { finish(); }
  // Ends the line (before other output follows).
  void finish() {
    if (on_ && shown_)
      std::fputs("\n", stderr);
    shown_ = false;
  }
  bool active() const { return on_; }
  void step(uint64_t done) {
    if (!on_)
      return;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    if (done < total_ && s - last_ < 0.2)
      return; // at most five updates a second
    last_ = s;
    shown_ = true;
    std::fprintf(stderr, "\r%s: %llu of %llu %s, %.1f s", what_.c_str(), static_cast<unsigned long long>(done),
                 static_cast<unsigned long long>(total_), unit_.c_str(), s);
    std::fflush(stderr);
  }

private:
  std::string what_, unit_;
  uint64_t total_;
  bool on_, shown_ = false;
  double last_ = -1;
  std::chrono::steady_clock::time_point t0_;
};

} // namespace pwsim::cli
