// Test helpers. SimGrid allows one engine per process, so every simulation
// in a test runs in a forked child that returns its results as text; the
// parent makes the assertions. This keeps the test binaries correct whether
// ctest runs one test per process or a person runs the whole binary.
#pragma once

#include <functional>
#include <string>

namespace pwsim::test {

// Runs fn in a child process and returns what it returned. A child that
// throws or dies makes this throw std::runtime_error with the reason.
std::string run_isolated(const std::function<std::string()>& fn);

struct CommandResult {
  int exit_status = -1;
  std::string out;
  std::string err;
};
// Runs a shell command, capturing stdout and stderr.
CommandResult run_command(const std::string& command);

std::string read_text(const std::string& path);
void write_text(const std::string& path, const std::string& text);
// A fresh empty folder under the build tree's temporary space.
std::string temp_dir(const std::string& name);

inline std::string source_path(const std::string& rel) { return std::string(PWSIM_SOURCE_DIR) + "/" + rel; }

} // namespace pwsim::test
