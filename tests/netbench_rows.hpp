// The netbench JSON rows of a platform, for the CLI tests that check a
// micro-benchmark's time against its closed form (test_cli.cpp,
// test_machine_change.cpp).
#pragma once

#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "harness.hpp"

namespace pwsim::test {

// `pwsim netbench --platform PLATFORM --json FILE EXTRA`, its rows parsed.
inline nlohmann::json netbench_rows(const std::string& platform, const std::string& extra) {
  const std::string out = temp_dir("netbench_rows") + "/rows.json";
  const auto r = run_command(std::string(PWSIM_BINARY) + " netbench --platform " + platform + " --json " + out + " " +
                             extra);
  EXPECT_EQ(r.exit_status, 0) << r.err;
  return nlohmann::json::parse(read_text(out));
}

// The row of `pattern`.
inline const nlohmann::json& row(const nlohmann::json& rows, const std::string& pattern) {
  for (const auto& r : rows)
    if (r["pattern"] == pattern)
      return r;
  throw std::runtime_error("no row " + pattern);
}

} // namespace pwsim::test
