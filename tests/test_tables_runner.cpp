// `pwsim tables` runs its frames through the runner of `render --views
// --variants` (cli/frame_runner.hpp): the same frames, field for field, and
// a refused frame handled as render --keep-going handles it. A table that
// built its frames on its own again (another request, another platform
// load, its own refusal handling) fails here.
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "harness.hpp"

using nlohmann::json;
namespace test = pwsim::test;

namespace {

std::string cmd(const std::string& args) { return std::string(PWSIM_BINARY) + " " + args; }
std::string mp2() { return test::source_path("platforms/mp2-4096.xml"); }

// A frame's report without what differs between two runs of it: the wall
// times and the command line that ran it.
json comparable(json frame) {
  frame.erase("wall_s");
  if (frame.contains("rerun"))
    frame["rerun"].erase("command_line");
  return frame;
}

json frames_of(const std::string& path) { return json::parse(test::read_text(path))["frames"]; }

// The two runs' frames, one for one; the difference printed as a JSON patch.
void expect_same_frames(const json& tables, const json& render) {
  ASSERT_EQ(tables.size(), render.size());
  for (size_t k = 0; k < tables.size(); ++k) {
    const json t = comparable(tables[k]), r = comparable(render[k]);
    EXPECT_EQ(t, r) << "frame " << k << ": " << json::diff(r, t).dump();
  }
}

std::string line_with(const std::string& text, const std::string& what) {
  const size_t at = text.find(what);
  if (at == std::string::npos)
    return "";
  const size_t from = text.rfind('\n', at) == std::string::npos ? 0 : text.rfind('\n', at) + 1;
  return text.substr(from, text.find('\n', at) - from);
}

} // namespace

// tables --report writes every frame's run report; they are the reports
// render --variants --views --no-reference writes of the same frames, key
// for key and bit for bit (a render setting given to both), and the row
// is their average.
TEST(CliTablesRunner, FramesAreRenderVariantsFramesFieldForField) {
  const std::string dir = test::temp_dir("tables-runner");
  const std::string same = " --platform " + mp2() + " --volume box64 --variants 0,5 --views '30,20,0;45,30,15' --slack 2";
  const auto t = test::run_command(cmd("tables" + same + " --json " + dir + "/t.json --report " + dir + "/tf.json"));
  ASSERT_EQ(t.exit_status, 0) << t.err;
  const auto r = test::run_command(cmd("render" + same + " --no-reference --report " + dir + "/rf.json"));
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const json tf = frames_of(dir + "/tf.json"), rf = frames_of(dir + "/rf.json");
  expect_same_frames(tf, rf);
  ASSERT_EQ(tf.size(), 4u);
  EXPECT_EQ(tf[2]["variant"], "5");
  EXPECT_EQ(tf[2]["octree"]["slack"], 2);
  const json rows = json::parse(test::read_text(dir + "/t.json"))["rows"];
  ASSERT_EQ(rows.size(), 2u);
  for (size_t i = 0; i < 2; ++i) { // exact: the row sums its views in order and divides by their count
    const double rot = (tf[2 * i]["time_s"]["rotation"].get<double>() + tf[2 * i + 1]["time_s"]["rotation"].get<double>()) / 2;
    EXPECT_EQ(rows[i]["rotation_s"].get<double>(), rot) << i;
    EXPECT_EQ(rows[i]["nodes"], tf[2 * i + 1]["nodes"]["total"]) << i;
  }
}

// A frame that does not fit (variant 3's octree above a PE memory of 3800
// bytes; variant 0 needs 3688): without --keep-going tables stops with
// render's line and exit status 2; with it, the refusal is said on stderr
// and listed in --report as render --keep-going says and lists it, the
// variant has no row, and the JSON's "refused" holds the refusal.
TEST(CliTablesRunner, ARefusedFrameIsHandledAsRenderKeepGoingHandlesIt) {
  const std::string dir = test::temp_dir("tables-runner-refused");
  const std::string same = " --platform " + mp2() + " --volume box64 --variants 0,3 --views 30,20,0 " +
                           "--machine pe_memory_bytes=3800";
  const auto stop_t = test::run_command(cmd("tables" + same));
  const auto stop_r = test::run_command(cmd("render" + same + " --no-reference"));
  EXPECT_EQ(stop_t.exit_status, 2);
  EXPECT_EQ(stop_r.exit_status, 2);
  EXPECT_EQ(stop_t.err, stop_r.err);
  const auto t = test::run_command(cmd("tables" + same + " --keep-going --json " + dir + "/t.json --report " + dir +
                                         "/tf.json"));
  ASSERT_EQ(t.exit_status, 0) << t.err;
  const auto r = test::run_command(cmd("render" + same + " --keep-going --no-reference --report " + dir + "/rf.json"));
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const std::string said = line_with(r.err, "pwsim render: frame 1 (variant 3, view 30,20,0) refused: ");
  ASSERT_NE(said, "") << r.err;
  EXPECT_NE(said.find("needs 3976 bytes"), std::string::npos) << said;
  EXPECT_EQ(line_with(t.err, "refused: "), "pwsim tables" + said.substr(std::string("pwsim render").size()));
  const json tf = frames_of(dir + "/tf.json"), rf = frames_of(dir + "/rf.json");
  expect_same_frames(tf, rf);
  ASSERT_EQ(tf.size(), 2u);
  EXPECT_TRUE(tf[1].contains("error")) << tf[1];
  const json tj = json::parse(test::read_text(dir + "/t.json"));
  ASSERT_EQ(tj["rows"].size(), 1u);
  EXPECT_EQ(tj["rows"][0]["variant"], "0");
  EXPECT_EQ(tj["refused"], json::array({rf[1]}));
}
