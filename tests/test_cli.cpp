// pwsim end to end: usage, bad input (exit status 2 and one line naming the
// file or value), JSON output, and the platform file as the only source of
// machine parameters (edit a copy, the times follow the formula).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "harness.hpp"
#include "netbench_rows.hpp"
#include "platform_spec.hpp"
#include "variants.hpp"

using namespace pwsim;
using nlohmann::json;

namespace {

std::string pwsim_cmd(const std::string& args) { return std::string(PWSIM_BINARY) + " " + args; }

int line_count(const std::string& s) {
  int n = 0;
  for (char c : s)
    n += c == '\n';
  return n;
}

// A bad-input run: exit status 2, exactly one line on stderr containing
// `needle`, no SimGrid abort text.
void expect_bad_input(const std::string& args, const std::string& needle) {
  const auto r = test::run_command(pwsim_cmd(args));
  EXPECT_EQ(r.exit_status, 2) << args << "\n" << r.err;
  EXPECT_EQ(line_count(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("xbt"), std::string::npos) << r.err;
}

std::string platform_text() { return test::read_text(test::source_path("platforms/mp1-1024.xml")); }

// Replaces attribute `attr` of <cluster id="id"> in a platform's text.
std::string with_cluster_attr(std::string text, const std::string& id, const std::string& attr,
                              const std::string& value) {
  const auto a = text.find("<cluster id=\"" + id + "\"");
  const auto b = text.find("/>", a);
  std::string el = text.substr(a, b - a);
  el = std::regex_replace(el, std::regex(" " + attr + "=\"[^\"]*\""), " " + attr + "=\"" + value + "\"");
  text.replace(a, b - a, el);
  return text;
}

using test::row;
json run_json(const std::string& platform, const std::string& extra) { return test::netbench_rows(platform, extra); }

} // namespace

TEST(Cli, HelpListsSubcommands) {
  const auto r = test::run_command(pwsim_cmd("--help"));
  EXPECT_EQ(r.exit_status, 0);
  EXPECT_NE(r.out.find("netbench"), std::string::npos);
  EXPECT_NE(r.out.find("platform"), std::string::npos);
  const auto n = test::run_command(pwsim_cmd("netbench --help"));
  EXPECT_EQ(n.exit_status, 0);
  EXPECT_NE(n.out.find("--fidelity"), std::string::npos);
}

// `pwsim variants` lists the registry: one line per row, in its order, its
// name first, then its description and machine models; `--json` the same
// rows; the help and the error for an unknown variant name the same rows.
TEST(Cli, VariantsListsTheRegistry) {
  const auto r = test::run_command(pwsim_cmd("variants"));
  ASSERT_EQ(r.exit_status, 0) << r.err;
  std::istringstream lines(r.out);
  std::vector<std::string> got;
  for (std::string line; std::getline(lines, line);)
    got.push_back(line);
  ASSERT_EQ(got.size(), variant_registry().size()) << r.out;
  for (size_t i = 0; i < got.size(); ++i) {
    const VariantInfo& v = variant_registry()[i];
    EXPECT_EQ(got[i].substr(0, got[i].find(' ')), v.name);
    EXPECT_NE(got[i].find(" " + v.description + " [" + v.machine_models() + "]"), std::string::npos) << got[i];
  }
  const auto j = test::run_command(pwsim_cmd("variants --json"));
  ASSERT_EQ(j.exit_status, 0) << j.err;
  const json rows = json::parse(j.out);
  ASSERT_EQ(rows.size(), variant_registry().size());
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i]["name"], variant_registry()[i].name);
    EXPECT_TRUE(rows[i]["settings_acting"]["simd"].is_array());
  }
  const auto help = test::run_command(pwsim_cmd("--help"));
  for (const VariantInfo& v : variant_registry())
    EXPECT_NE(help.out.find(v.name), std::string::npos) << v.name;
  const auto bad = test::run_command(pwsim_cmd("render --platform " + test::source_path("platforms/mp2-4096.xml") +
                                               " --volume box64 --variant no-such-variant"));
  EXPECT_EQ(bad.exit_status, 2);
  EXPECT_NE(bad.err.find("variant 'no-such-variant'"), std::string::npos);
  EXPECT_NE(bad.err.find(variant_names()), std::string::npos) << bad.err;
}

// The MIMD program's options and --balance-by are refused likewise where
// no frame of the run uses them; --seed, the run's, is taken everywhere.
TEST(CliSettingScope, AnOptionActingOnNoFrameIsRefusedNamingWhereItActs) {
  const std::string mp2 = "render --platform " + test::source_path("platforms/mp2-4096.xml") + " --volume box64 ";
  const std::string t3d = "render --platform " + test::source_path("platforms/t3d-16.xml") + " --volume box64 ";
  expect_bad_input(mp2 + "--variant 0 --own-chunk 3",
                   "--own-chunk acts on no frame of this run (variant 0 on a SIMD platform, ");
  expect_bad_input(mp2 + "--variant dynamic --flush-records 16", "): it acts on MIMD platforms");
  expect_bad_input(t3d + "--variant 5 --steal-chunk 4",
                   "(variant 5 on a MIMD platform, " + test::source_path("platforms/t3d-16.xml") +
                       "): it acts on MIMD platforms, dynamically balanced variants");
  expect_bad_input(t3d + "--variants 0,4 --steal-attempts 2",
                   "--steal-attempts acts on no frame of this run (variants 0,4");
  expect_bad_input(mp2 + "--variant 4 --balance-by work", "it acts on statically balanced variants");
  // shear-warp's rows (another algorithm) read none of the MIMD program's options
  expect_bad_input(t3d + "--variant shear-warp --flush-records 4",
                   "--flush-records acts on no frame of this run (variant shear-warp on a MIMD platform, ");
  expect_bad_input(t3d + "--variants shear-warp,shear-warp-rle --own-chunk 4",
                   "): it acts on MIMD platforms, permutation-warping variants");
  const std::string ok = " --no-reference --report " + test::temp_dir("scope-options") + "/r.json ";
  const std::vector<std::string> taken{t3d + "--variants 4,dynamic --steal-chunk 4",
                                       t3d + "--variant 5 --balance-by work", mp2 + "--variant 5 --balance-by work",
                                       t3d + "--variant 0 --seed 3 --own-chunk 2", mp2 + "--variant 0 --seed 3",
                                       t3d + "--variants 0,shear-warp --flush-records 4"};
  for (const std::string& args : taken) {
    const auto r = test::run_command(pwsim_cmd(args + ok));
    EXPECT_EQ(r.exit_status, 0) << args << "\n" << r.err;
  }
}

// A render setting given a value other than its default where no frame of
// the run uses it is refused in one line naming where it acts; a run with
// one frame it acts on takes it, and so does its default given explicitly.
TEST(CliSettingScope, ASettingActingOnNoFrameIsRefusedNamingWhereItActs) {
  const std::string mp2 = "render --platform " + test::source_path("platforms/mp2-4096.xml") + " --volume box64 ";
  expect_bad_input(mp2 + "--variant 0 --node-sampling exact",
                   "render.node_sampling = exact acts on no frame of this run (variant 0 on a SIMD platform): it "
                   "acts on the octree variants (here: 1, 2, 3, 4, 5, dynamic,");
  expect_bad_input(mp2 + "--variants 0,precomposite --set render.node_order=size", "variants 0, precomposite");
  expect_bad_input(mp2 + "--variant 5 --set render.schedule=natural", "(here: 0, precomposite)");
  expect_bad_input(mp2 + "--variant 4 --slack 8", "with static balancing, on SIMD platforms (here: 2, 3, 5,");
  expect_bad_input("render --platform " + test::source_path("platforms/t3d-256.xml") +
                       " --volume box64 --variant 5 --slack 8",
                   "on SIMD platforms (none on this platform); leave it at its default, 4");
  expect_bad_input(mp2 + "--variant 5 --static-balancing passes --slack 8",
                   "render.slack = 8 acts on no frame of this run: static_balancing = \"passes\" balances in one "
                   "round");
  const std::string scene = test::temp_dir("scope") + "/exact.toml";
  test::write_text(scene, "[volume]\nsource = \"box64\"\n[render]\nnode_sampling = \"exact\"\n");
  expect_bad_input("render --platform " + test::source_path("platforms/mp2-4096.xml") + " --scene " + scene +
                       " --variant 0",
                   "render.node_sampling = exact acts on no frame");
  const std::string mp1 = "render --platform " + test::source_path("platforms/mp1-1024.xml") +
                          " --volume box64 --no-reference --report " + test::temp_dir("scope") + "/r.json ";
  for (const std::string ok : {"--variants 0,1 --node-sampling exact", "--variant 0 --node-sampling centre",
                               "--variant 0 --schedule natural", "--variant 5 --static-balancing passes --slack 4",
                               "--variant 5 --slack 8"}) {
    const auto r = test::run_command(pwsim_cmd(mp1 + ok));
    EXPECT_EQ(r.exit_status, 0) << ok << "\n" << r.err;
  }
}

TEST(Cli, UsageErrorsExitTwo) {
  expect_bad_input("", "subcommand");
  expect_bad_input("rendr --platform x.xml", "'rendr' is not a subcommand (netbench, render, tables,");
  expect_bad_input("netbench --platform " + test::source_path("platforms/cs2-256.xml") + " --seed -1", "'-1' is not a whole number");
  expect_bad_input("render --platform x.xml --volume box64 --seed 18446744073709551616", "'18446744073709551616' is not");
  expect_bad_input("netbench --platform platforms/x.xml --no-such-option", "--no-such-option");
  expect_bad_input("netbench --platform " + test::source_path("platforms/mp1-1024.xml") + " --fidelity medium",
                   "medium");
  expect_bad_input("netbench", "--platform");
}

TEST(Cli, MissingPlatformFile) { expect_bad_input("netbench --platform /no/such.xml", "/no/such.xml"); }

TEST(Cli, MalformedPlatform) {
  const std::string f = test::temp_dir("bad") + "/broken.xml";
  test::write_text(f, platform_text().substr(0, 2000));
  expect_bad_input("netbench --platform " + f, f + ":");
}

TEST(Cli, PlatformLackingAProperty) {
  const std::string f = test::temp_dir("bad") + "/noprop.xml";
  test::write_text(f, std::regex_replace(platform_text(), std::regex("<prop id=\"clock_hz\"[^>]*>"), ""));
  expect_bad_input("netbench --platform " + f, "clock_hz");
  expect_bad_input("platform --platform " + f, "clock_hz");
}

TEST(Cli, PlatformThatSimGridRefuses) {
  // Well-formed XML, all properties, but an element SimGrid does not know.
  const std::string f = test::temp_dir("bad") + "/unknown.xml";
  auto text = platform_text();
  text.replace(text.find("<cluster id=\"acu\""), 0, "<frobnicate/>\n    ");
  test::write_text(f, text);
  expect_bad_input("netbench --platform " + f, "unknown.xml");
}

// SimGrid settings (--cfg) that SimGrid 3.32 hangs, segfaults or aborts
// on, and ones it refuses itself: each is exit status 2 and one line naming
// the setting, before any simulation.
TEST(Cli, SimGridSettingsSimGridCannotRunWithExitTwo) {
  const std::string mp2 = test::source_path("platforms/mp2-4096.xml");
  const std::string run = "render --platform " + mp2 + " --volume box64 --no-reference --cfg ";
  expect_bad_input(run + "surf/precision:-1", "surf/precision = '-1' must be a number in (0, 0.01]"); // hung
  expect_bad_input(run + "maxmin/precision:0", "maxmin/precision = '0'");                            // hung
  expect_bad_input(run + "maxmin/precision:1e9", "maxmin/precision = '1e9'");                        // aborted
  expect_bad_input(run + "network/model:ns-3", "network/model = 'ns-3' must be one of CM02");        // SIGFPE
  expect_bad_input(run + "contexts/stack-size:1", "contexts/stack-size = '1'");                      // SIGSEGV
  expect_bad_input(run + "network/latency-factor:-5", "network/latency-factor = '-5'"); // a shorter time, silently
  expect_bad_input(run + "foo", "--cfg foo: a SimGrid setting is NAME:VALUE");            // aborted
  expect_bad_input(run + "foo/bar:1", "--cfg foo/bar:1: SimGrid refused a setting: Bad config key: foo/bar");
  expect_bad_input(run + "tracing:maybe", "--cfg tracing:maybe: SimGrid refused a setting: not a boolean");
  // SimGrid reads one --cfg as several settings (split at commas and
  // spaces): each is checked, and several good ones pass.
  expect_bad_input(run + "tracing/precision:6,network/model:ns-3", "network/model = 'ns-3'"); // SIGFPE
  expect_bad_input(run + "maxmin/concurrency-limit:0", "maxmin/concurrency-limit = '0'");  // deadlock, abort
  expect_bad_input(run + "smpi/bw-factor:0:-1", "smpi/bw-factor = '0:-1'");                // abort
  // A refusal while a large frame's host inputs are being made beside the
  // platform load: they are stopped, and the refusal is the platform's.
  expect_bad_input("render --platform " + test::source_path("platforms/mp2-16384.xml") +
                       " --volume box256 --no-reference --cfg foo/bar:1",
                   "--cfg foo/bar:1: SimGrid refused a setting: Bad config key: foo/bar");
  // A value pwsim has a rule for and accepts runs.
  const auto ok = test::run_command(pwsim_cmd("netbench --max-distance 1 --repeats 0 --platform " + mp2 +
                                              " --cfg network/model:LV08 --cfg maxmin/precision:1e-6"
                                              " --cfg 'surf/precision:1e-9,maxmin/precision:1e-6'"
                                              " --cfg 'smpi/bw-factor:65472:0.94;15424:0.69'"));
  EXPECT_EQ(ok.exit_status, 0) << ok.err;
}

TEST(Cli, JsonRowsHaveTheConventionKeys) {
  const json rows = run_json(test::source_path("platforms/mp1-1024.xml"), "--max-distance 1 --repeats 2");
  ASSERT_TRUE(rows.is_array());
  for (const auto& r : rows)
    for (const char* k : {"network", "pattern", "bytes_per_pe", "simulated_s", "aggregate_bytes_per_s", "passes",
                          "collisions"})
      EXPECT_TRUE(r.contains(k)) << k;
  // The rows' values, not only their presence: an X-net shift is one step
  // of 1024 messages without collision; conflict-free takes one pass per
  // slot of a 16-PE cluster (by hand: every destination channel wanted by
  // one source channel); bit-reversal on 32x32 PEs 31 passes and 480
  // collisions (hand count, tests/test_router_schedule.cpp); random (seed
  // 1) more passes than conflict-free and at least one collision; every
  // row's aggregate bandwidth is its bytes over its time.
  const json& shift = row(rows, "shift-1-E");
  EXPECT_EQ(shift["messages"], 1024);
  EXPECT_EQ(shift["collisions"], 0);
  EXPECT_EQ(row(rows, "conflict-free")["passes"], 16);
  EXPECT_EQ(row(rows, "conflict-free")["collisions"], 0);
  EXPECT_EQ(row(rows, "bit-reversal")["passes"], 31);
  EXPECT_EQ(row(rows, "bit-reversal")["collisions"], 480);
  EXPECT_GT(row(rows, "random")["passes"].get<int>(), 16);
  EXPECT_GT(row(rows, "random")["collisions"].get<int>(), 0);
  EXPECT_EQ(row(rows, "random")["seed"], 1);
  for (const auto& r : rows) {
    const double want = r["bytes_per_pe"].get<double>() * r["messages"].get<double>() / r["simulated_s"].get<double>();
    EXPECT_NEAR(r["aggregate_bytes_per_s"].get<double>(), want, 1e-9 * want) << r["pattern"];
  }
}

TEST(Cli, SameInputsSameOutputs) {
  const std::string p = test::source_path("platforms/mp1-1024.xml");
  json a = run_json(p, "--max-distance 2 --repeats 4 --seed 9");
  json b = run_json(p, "--max-distance 2 --repeats 4 --seed 9");
  for (auto* j : {&a, &b})
    for (auto& r : *j)
      r.erase("wall_s");
  EXPECT_EQ(a.dump(), b.dump());
}

// Edit a copy of a platform: the affected operation changes as the formula
// says, and nothing else does.
TEST(PlatformIsTheModel, DoublingXnetBandwidth) {
  const std::string dir = test::temp_dir("double");
  const std::string base = test::source_path("platforms/mp1-1024.xml");
  const auto spec = PlatformSpec::load(base);
  const double bw = spec.xnet().bw_Bps;
  char v[64];
  std::snprintf(v, sizeof v, "%.17gBps", 2 * bw);
  const std::string copy = dir + "/fast-xnet.xml";
  test::write_text(copy, with_cluster_attr(platform_text(), "xnet", "bw", v));
  const std::string args = "--max-distance 2 --repeats 0";
  const json before = run_json(base, args), after = run_json(copy, args);
  const double lat = spec.xnet().lat_s;
  const double bytes = 4;
  // hop = 2 lat + bytes / bw  ->  2 lat + bytes / (2 bw)
  EXPECT_NEAR(row(before, "shift-1-E")["simulated_s"].get<double>(), 2 * lat + bytes / bw, 1e-9 * (bytes / bw));
  EXPECT_NEAR(row(after, "shift-1-E")["simulated_s"].get<double>(), 2 * lat + bytes / (2 * bw),
              1e-9 * (bytes / bw));
  EXPECT_NEAR(row(after, "shift-2-NW")["simulated_s"].get<double>(), 2 * (2 * lat + bytes / (2 * bw)),
              1e-9 * (bytes / bw));
  // The router did not change.
  // (Not bit-equal: a duration is a difference of clock dates, and the
  // router rows start at a different date after faster shifts.)
  const double cf = row(before, "conflict-free")["simulated_s"];
  EXPECT_NEAR(row(after, "conflict-free")["simulated_s"].get<double>(), cf, 1e-9 * cf);
}

TEST(PlatformIsTheModel, DoublingRouterLatency) {
  const std::string dir = test::temp_dir("double");
  const std::string base = test::source_path("platforms/mp1-1024.xml");
  const auto spec = PlatformSpec::load(base);
  const double lat = spec.router().lat_s, bw = spec.router().bw_Bps;
  char v[64];
  std::snprintf(v, sizeof v, "%.17gs", 2 * lat);
  const std::string copy = dir + "/slow-router.xml";
  test::write_text(copy, with_cluster_attr(platform_text(), "router", "lat", v));
  const std::string args = "--max-distance 1 --repeats 0";
  const json before = run_json(base, args), after = run_json(copy, args);
  const double bytes = 4;
  // 16 passes of (2 lat + bytes / bw)  ->  16 passes of (4 lat + bytes / bw)
  EXPECT_NEAR(row(before, "conflict-free")["simulated_s"].get<double>(), 16 * (2 * lat + bytes / bw), 1e-12);
  EXPECT_NEAR(row(after, "conflict-free")["simulated_s"].get<double>(), 16 * (4 * lat + bytes / bw), 1e-12);
  EXPECT_EQ(row(before, "random")["passes"], row(after, "random")["passes"]);
  const double hop = row(before, "shift-1-E")["simulated_s"];
  EXPECT_NEAR(row(after, "shift-1-E")["simulated_s"].get<double>(), hop, 1e-9 * hop);
}

namespace {

std::string mp2() { return test::source_path("platforms/mp2-4096.xml"); }

std::string scene_with_raw(const std::string& dir, const std::string& dims, const std::string& type) {
  const std::string scene = dir + "/scene.toml";
  test::write_text(scene, "[volume]\nsource = \"v.raw\"\ndims = " + dims + "\ntype = \"" + type + "\"\n");
  return scene;
}

} // namespace

TEST(CliRender, WritesImagesReportAndSummary) {
  const std::string dir = test::temp_dir("render");
  const auto r = test::run_command(pwsim_cmd("render --platform " + mp2() + " --volume ball64 --view 30,20,10 --image " +
                                             dir + "/ball.png --report " + dir + "/ball.json"));
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_NE(r.out.find("rotation"), std::string::npos);
  EXPECT_NE(r.out.find("collisions"), std::string::npos);
  EXPECT_NE(r.out.find("wall"), std::string::npos);
  const json rep = json::parse(test::read_text(dir + "/ball.json"));
  EXPECT_EQ(rep["image"]["file"], dir + "/ball.png");
  EXPECT_LE(rep["image"]["max_abs_diff_float_vs_reference"].get<double>(), 1e-6);
  EXPECT_TRUE(std::filesystem::exists(dir + "/ball.png"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/ball.exr"));
}

TEST(CliRender, BadInputExitsTwo) {
  const std::string dir = test::temp_dir("badrender");
  expect_bad_input("render --platform " + mp2() + " --volume /no/such/v.nrrd", "/no/such/v.nrrd");
  expect_bad_input("render --platform " + mp2() + " --volume box64 --view 30,20", "30,20");
  expect_bad_input("render --platform " + mp2() + " --volume box64 --view a,b,c", "a,b,c");
  expect_bad_input("render --platform " + mp2() + " --volume box64 --variant 9", "variant '9'");
  // A setting option's bad choice names the option and the nearest choice
  // (the scene reader's check, from the setting's one declaration).
  expect_bad_input("render --platform " + mp2() + " --volume box64 --node-sampling exakt",
                   "--node-sampling exakt: node_sampling 'exakt' is not centre or exact; did you mean 'exact'?");
  expect_bad_input("tables --platform " + mp2() + " --volume box64 --slack 0",
                   "--slack 0: slack must be a whole number from 1 to 1000000");
  expect_bad_input("render --platform " + mp2() + " --volume box64 --set render.node_sampeling=exact",
                   "unknown key 'node_sampeling' in [render]");
  expect_bad_input("render --platform " + mp2() + " --volume box64 --variant ''", "variant '' is not");
  expect_bad_input("render --platform " + mp2() + " --volume box64 --variants ,", "--variants ',' is an empty list");
  expect_bad_input("render --platform " + mp2() + " --volume box64 --early-termination 0",
                   "--early-termination 0: early_termination must be in (0, 1]");
  expect_bad_input("render --platform " + mp2() + " --volume box64 --float-image " + dir + "/f.png",
                   "the float image is .exr or .tif");
  expect_bad_input("render --platform " + mp2() + " --volume box64 --timeline-pes 0-3", "--timeline");
  expect_bad_input("render --volume box64 --views '1,2,3;4,5,6' --dump-scene", "--dump-scene prints one scene");
  // Output paths are checked before the run: a directory (the rename at
  // the end failed, after the frame), for every frame of several.
  std::filesystem::create_directories(dir + "/out.png");
  expect_bad_input("render --platform " + mp2() + " --volume box64 --image " + dir + "/out.png", "it is a directory");
  std::filesystem::create_directories(dir + "/f-0-1.png");
  expect_bad_input("render --platform " + mp2() + " --volume box64 --views '1,2,3;4,5,6' --image " + dir + "/f.png",
                   "f-0-1.png': it is a directory");
  expect_bad_input("tables --platform " + mp2() + " --volume box64 --json " + dir, "it is a directory");
  expect_bad_input("render --platform " + mp2() + " --volume box64 --image " + dir + "/i.jpg", "i.jpg: image name must end");
  // A timeline path that cannot be written is bad input, not a frame
  // --keep-going would list as refused (and exit 0).
  expect_bad_input("render --platform " + mp2() + " --volume box64 --variants 0,3 --keep-going --timeline /nonexistent/t.json",
                   "cannot write '/nonexistent/t-0-0.json'");
  expect_bad_input("render --platform " + mp2() + " --volume box64 --variant 0,3", "variant '0,3'"); // one name; --variants lists
  expect_bad_input("render --platform " + mp2() + " --volume nosuch64", "nosuch64");
  expect_bad_input("render --platform " + mp2() + " --volume BOX64", "BOX64: neither a built-in volume (box64,");
  expect_bad_input("render --platform " + mp2() + " --volume " + dir + "/none.raw", "none.raw': no such file");
  // Numbers that are not finite (the scene file refuses them too).
  expect_bad_input("render --platform " + mp2() + " --volume box64 --threshold nan", "'nan' is not a finite number");
  expect_bad_input("render --platform " + mp2() + " --volume box64 --threshold 1e400", "'1e400' is not a finite");
  expect_bad_input("render --platform " + mp2() + " --volume box64 --early-termination inf",
                   "--early-termination inf: early_termination must be finite");
  // A raw volume: truncated, then wrongly sized.
  test::write_text(dir + "/v.raw", std::string(64 * 64 * 63, '\x10'));
  expect_bad_input("render --platform " + mp2() + " --scene " + scene_with_raw(dir, "[64, 64, 64]", "uint8"),
                   "truncated");
  expect_bad_input("render --platform " + mp2() + " --scene " + scene_with_raw(dir, "[32, 32, 32]", "uint8"),
                   "wrong dims");
  // NaN in a float volume.
  std::vector<float> f(64 * 64 * 64, 1.0f);
  f[100] = std::nanf("");
  test::write_text(dir + "/v.raw", std::string(reinterpret_cast<const char*>(f.data()), f.size() * 4));
  expect_bad_input("render --platform " + mp2() + " --scene " + scene_with_raw(dir, "[64, 64, 64]", "float32"),
                   "NaN");
  // A scene value out of range names the file and line.
  test::write_text(dir + "/bad.toml", "[volume]\nsource = \"box64\"\n[classification]\nopacity = [[0, -2.0]]\n");
  expect_bad_input("render --platform " + mp2() + " --scene " + dir + "/bad.toml", "bad.toml:4:");
  expect_bad_input("render --platform " + mp2() + " --scene " + dir + "/none.toml", "none.toml");
  // Dims the machine's blocks do not divide: variant 0 pads, the octree
  // variants refuse.
  test::write_text(dir + "/v.raw", std::string(30 * 30 * 30, '\x10'));
  expect_bad_input("render --platform " + mp2() + " --variant 3 --scene " + scene_with_raw(dir, "[30, 30, 30]", "uint8"),
                   "divisible");
}

// Every file of the malformed corpus (tests/corpus/make_corpus.py) gives
// exit status 2 and one line that says why (each file's expected reason
// below; a file without one, or one listed but missing, fails), under a 3
// GB address-space limit so that an allocation the size of a bogus header
// would fail the test, and within a time limit (no hang).
TEST(CliCorpus, EveryMalformedFileExitsTwo) {
  const std::map<std::string, std::string> reason{
      {"platform-binary.xml", "platform-binary.xml:5: malformed XML"},
      {"platform-config-model.xml", "platform-config-model.xml:14: <config>: SimGrid setting network/model = 'ns-3' must be one of"},
      {"platform-config-precision.xml", "platform-config-precision.xml:20: <config>: SimGrid setting surf/precision = '-1'"},
      {"platform-config-unknown.xml", "platform-config-unknown.xml: SimGrid refused the platform: Bad config key: foo/bar"},
      {"platform-cycles-huge.xml", "property 'cycles_composite' = '4611686018427387904' is more than 1e9 cycles"},
      {"platform-speed-clock.xml", "cluster 'xnet': speed differs from clock_hz"},
      {"platform-prop-typo.xml", "property 'cycles_compsite' = '1' is not a property of the SIMD model (pwsim platform "
                                 "--list-params); did you mean 'cycles_composite'?"},
      {"platform-empty.xml", "platform-empty.xml:1: malformed XML: No document element found"},
      {"platform-html.xml", "not a SimGrid platform (no <platform> element)"},
      {"platform-no-props.xml", "lacks the property 'pwsim_platform_format'"},
      {"platform-no-zone.xml", "the platform has no <zone>"},
      {"platform-not-xml.xml", "platform-not-xml.xml:1: malformed XML"},
      {"platform-truncated.xml", "platform-truncated.xml:3: malformed XML: Start-end tags mismatch"},
      {"scene-binary.toml", "scene-binary.toml:1: Error while parsing root table"},
      {"scene-empty.toml", "scene-empty.toml: the scene has no [volume] section"},
      {"scene-filter.toml", "scene-filter.toml:4: filter 'cubic' is not nearest or trilinear or tricubic; did you mean 'tricubic'?"},
      {"scene-halo.toml", "scene-halo.toml:4: halo must be a whole number from 1 to 16"},
      {"scene-light-zero.toml", "scene-light-zero.toml:4: a light's direction must not be zero"},
      {"scene-missing-file.toml", "does-not-exist.nrrd': no such file"},
      {"scene-no-volume.toml", "scene-no-volume.toml: the scene has no [volume] section"},
      {"scene-not-toml.toml", "scene-not-toml.toml:1: Error while parsing table header"},
      {"scene-opacity-order.toml", "scene-opacity-order.toml:4: opacity points must be in increasing value order"},
      {"scene-opacity-range.toml", "scene-opacity-range.toml:4: opacity output 2 is outside [0, 1]"},
      {"scene-raw-huge-dims.toml", "dims 65536 x 65536 x 65536 exceed the limit of 2^30 voxels"},
      {"scene-raw-no-dims.toml", "volume-tiny.raw: a raw volume needs its dims and type"},
      {"scene-unknown-key.toml", "scene-unknown-key.toml:3: unknown key 'colour' in [volume]"},
      {"scene-unknown-section.toml", "scene-unknown-section.toml:3: unknown key 'camera' in the scene"},
      {"scene-view-inf.toml", "scene-view-inf.toml:4: rotation_deg must be finite"},
      {"scene-view-string.toml", "scene-view-string.toml:4: rotation_deg must be three numbers"},
      {"scene-view-two.toml", "scene-view-two.toml:4: rotation_deg must be three numbers"},
      {"volume-2d.nrrd", "volume-2d.nrrd: NRRD has 2 axes; pwsim needs 3"},
      {"volume-bad-datatype.nii", "volume-bad-datatype.nii: not a readable NIfTI file"},
      {"volume-bad-magic.nrrd", "volume-bad-magic.nrrd: not a readable NRRD header"},
      {"volume-bad.den", "volume-bad.den: not a .den file (version word is not 1)"},
      {"volume-empty.nrrd", "volume-empty.nrrd: not a readable NRRD header"},
      {"volume-garbage.nii", "volume-garbage.nii: not a readable NIfTI file"},
      {"volume-huge.nii", "volume-huge.nii: dims 30000 x 30000 x 30000 exceed the limit of 2^30 voxels"},
      {"volume-huge.nrrd", "volume-huge.nrrd: dims 100000 x 100000 x 100000 exceed the limit of 2^30 voxels"},
      {"volume-short.den", "volume-short.den: truncated .den data (0 of 27000000 bytes)"},
      {"volume-short.nii", "volume-short.nii: truncated NIfTI data (1352 of 262496 bytes)"},
      {"volume-short.nrrd", "volume-short.nrrd: cannot read the NRRD data"},
      {"volume-tiny.raw", "volume-tiny.raw: a raw volume needs its dims and type"},
      {"volume-unknown.xyz", "volume-unknown.xyz: neither a built-in volume (box64"},
  };
  const std::string dir = test::source_path("tests/corpus");
  std::set<std::string> seen;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name == "make_corpus.py" || !e.is_regular_file()) // a __pycache__/ is no corpus file
      continue;
    std::string args;
    if (name.rfind("scene-", 0) == 0)
      args = "render --no-reference --platform " + mp2() + " --scene " + e.path().string();
    else if (name.rfind("platform-", 0) == 0)
      args = "netbench --max-distance 1 --repeats 0 --platform " + e.path().string();
    else if (name.rfind("volume-", 0) == 0)
      args = "render --no-reference --platform " + mp2() + " --volume " + e.path().string();
    ASSERT_FALSE(args.empty()) << name << ": a corpus file of no known kind";
    const auto want = reason.find(name);
    ASSERT_NE(want, reason.end()) << name << ": no expected reason in this test";
#if defined(__SANITIZE_ADDRESS__)
    // AddressSanitizer reserves terabytes of address space for its shadow:
    // no ulimit under it (it reports oversized allocations itself).
    const std::string limit;
#else
    const std::string limit = "ulimit -v 3000000; ";
#endif
    const auto r = test::run_command(limit + "timeout 60 " + pwsim_cmd(args));
    EXPECT_EQ(r.exit_status, 2) << name << ": " << r.err;
    EXPECT_EQ(line_count(r.err), 1) << name << ": " << r.err;
    EXPECT_NE(r.err.find(want->second), std::string::npos) << name << ": " << r.err;
    seen.insert(name);
  }
  EXPECT_EQ(seen.size(), reason.size()); // every listed file exists and was run
}

// `pwsim diff` (algorithms/run/report_diff.hpp) end to end, and what a
// report carries to rerun it (rerun.*, --set, --dump-scene).
namespace {

std::string box64_v5(const std::string& report, const std::string& extra = "") {
  return "render --platform " + mp2() + " --volume box64 --variant 5 --no-reference --report " + report + " " + extra;
}

json render_report(const std::string& report, const std::string& extra = "") {
  const auto r = test::run_command(pwsim_cmd(box64_v5(report, extra)));
  EXPECT_EQ(r.exit_status, 0) << r.err;
  return json::parse(test::read_text(report));
}

test::CommandResult diff(const std::string& args) { return test::run_command(pwsim_cmd("diff " + args)); }

} // namespace

TEST(CliDiff, ExitStatusFollowsTheTolerance) {
  const std::string dir = test::temp_dir("diff");
  const std::string a = dir + "/a.json", b = dir + "/b.json", c = dir + "/c.json";
  json rep = render_report(a);
  render_report(b);
  // Two runs of the same inputs agree (wall clock, file names ignored).
  const auto same = diff(a + " " + b);
  EXPECT_EQ(same.exit_status, 0) << same.out << same.err;
  EXPECT_NE(same.out.find("agree within tolerance"), std::string::npos) << same.out;
  // A number 1 % off: beyond the default tolerance, within --rel 0.02 or a rule.
  rep["time_s"]["total"] = rep["time_s"]["total"].get<double>() * 1.01;
  test::write_text(c, rep.dump(2));
  const auto off = diff(a + " " + c);
  EXPECT_EQ(off.exit_status, 1) << off.out << off.err;
  EXPECT_NE(off.out.find("! time_s.total: "), std::string::npos) << off.out;
  EXPECT_NE(off.out.find("relative change +0.0099"), std::string::npos) << off.out;
  EXPECT_EQ(diff(a + " " + c + " --rel 0.02").exit_status, 0);
  test::write_text(dir + "/tol.json", R"({"time_s.total": 0.02})");
  EXPECT_EQ(diff(a + " " + c + " --tolerances " + dir + "/tol.json").exit_status, 0);
  test::write_text(dir + "/tol.json", R"({"time_s.*": 0.001, "*": 1})");
  EXPECT_EQ(diff(a + " " + c + " --tolerances " + dir + "/tol.json").exit_status, 1);
  // A key in one report only.
  rep = json::parse(test::read_text(a));
  rep.erase("precompositing");
  test::write_text(c, rep.dump(2));
  const auto only = diff(a + " " + c);
  EXPECT_EQ(only.exit_status, 1);
  EXPECT_NE(only.out.find("- precompositing: an object of 2 keys (only in " + a + ")"), std::string::npos) << only.out;
  const auto swapped = diff(c + " " + a);
  EXPECT_NE(swapped.out.find("+ precompositing: "), std::string::npos) << swapped.out;
}

TEST(CliDiff, BadInputExitsTwo) {
  const std::string dir = test::temp_dir("diffbad");
  const std::string a = dir + "/a.json";
  render_report(a);
  test::write_text(dir + "/list.json", "[1, 2]");
  test::write_text(dir + "/text.json", "not json");
  test::write_text(dir + "/tol.json", R"({"time_s.*": -1})");
  expect_bad_input("diff " + a + " " + dir + "/list.json", "list.json: not a pwsim run report");
  expect_bad_input("diff " + a + " " + dir + "/text.json", "text.json: not JSON");
  expect_bad_input("diff " + a + " " + dir + "/none.json", "none.json");
  expect_bad_input("diff " + a + " " + a + " --tolerances " + dir + "/tol.json", "tol.json: the tolerance of 'time_s.*'");
  expect_bad_input("diff " + a + " " + a + " --tolerances " + dir + "/no-tol.json", "no-tol.json");
  expect_bad_input("diff " + a, "b");
  // 100,000 nested brackets overflowed the stack of the comparison; a
  // number beyond a double was an internal error.
  test::write_text(dir + "/deep.json", R"({"pwsim_version": "x", "time_s": {}, "d": )" + std::string(100000, '[') +
                                           std::string(100000, ']') + "}");
  expect_bad_input("diff " + a + " " + dir + "/deep.json", "deep.json: nested deeper than 256 levels");
  test::write_text(dir + "/big.json", R"({"pwsim_version": "x", "time_s": {"total": 1e999}})");
  expect_bad_input("diff " + a + " " + dir + "/big.json", "big.json: not JSON: [json.exception.out_of_range.406]");
  // Any two JSON documents with --any-json.
  EXPECT_EQ(diff("--any-json " + dir + "/list.json " + dir + "/list.json").exit_status, 0);
}

TEST(CliRerun, TheReportCarriesWhatRerunsIt) {
  const std::string dir = test::temp_dir("rerun");
  const json rep = render_report(dir + "/r.json");
  const json& re = rep["rerun"];
  EXPECT_EQ(re["command_line"][1], "render");
  EXPECT_EQ(re["command_line"].back(), dir + "/r.json");
  EXPECT_EQ(re["set"], json::array());
  EXPECT_EQ(re["scene"]["render"]["slack"], 4); // defaults filled in
  EXPECT_EQ(re["scene"]["render"]["filter"], "trilinear");
  EXPECT_EQ(re["scene"]["volume"]["source"], "box64");
  EXPECT_EQ(re["platform"]["props"]["pe_count"], "4096");
  EXPECT_EQ(re["platform"]["clusters"]["router"]["hosts"], 256);
  EXPECT_TRUE(re["platform"]["simgrid_config"].is_object());
  EXPECT_TRUE(std::regex_match(re["simgrid_version"].get<std::string>(), std::regex("[0-9]+\\.[0-9]+\\.[0-9]+")));
  EXPECT_TRUE(std::regex_match(re["git_commit"].get<std::string>(), std::regex("[0-9a-f]{40}|unknown")));
  EXPECT_EQ(re["pwsim_version"], rep["pwsim_version"]);
  // Same inputs, same bytes (but for the wall-clock field).
  json again = render_report(dir + "/r.json");
  json first = rep;
  first.erase("wall_s");
  again.erase("wall_s");
  EXPECT_EQ(first.dump(), again.dump());
}

TEST(CliRerun, SetOverridesAValueAndShowsInTheReport) {
  const std::string dir = test::temp_dir("set");
  const json base = render_report(dir + "/base.json");
  const json set = render_report(dir + "/set.json", "--set render.slack=8");
  EXPECT_EQ(set["rerun"]["set"], json::array({"render.slack=8"}));
  EXPECT_EQ(set["rerun"]["scene"]["render"]["slack"], 8);
  EXPECT_EQ(set["octree"]["slack"], 8);
  EXPECT_NE(set["load_balancing"]["nodes_moved"], base["load_balancing"]["nodes_moved"]);
  // The same run as the dedicated option.
  const json opt = render_report(dir + "/opt.json", "--slack 8");
  EXPECT_EQ(opt["load_balancing"], set["load_balancing"]);
  EXPECT_EQ(opt["time_s"], set["time_s"]);
  // A plain word is a string; a --set names itself in its errors.
  const json near = render_report(dir + "/near.json", "--set render.filter=nearest");
  EXPECT_EQ(near["filter"], "nearest");
  const std::string run = "render --platform " + mp2() + " --volume box64 --no-reference ";
  expect_bad_input(run + "--set render.no_such_key=1", "--set render.no_such_key=1: unknown key 'no_such_key'");
  expect_bad_input(run + "--set nosection.slack=1", "unknown section 'nosection'");
  expect_bad_input(run + "--set render.slack=abc", "--set render.slack=abc: slack must be a number");
  expect_bad_input(run + "--set render.slack=0", "--set render.slack=0: slack must be a whole number");
  expect_bad_input(run + "--set render.slack", "expected SECTION.KEY=VALUE");
  expect_bad_input(run + "--set 'view.rotation_deg=[1,2]'", "rotation_deg must be three numbers");
}

// Dumping the resolved scene, then loading the dump as a scene, gives the
// same dump: every value survives, defaults included.
TEST(CliRerun, DumpSceneRoundTrips) {
  const std::string dir = test::temp_dir("dump");
  test::write_text(dir + "/v.raw", std::string(32 * 32 * 32, '\x40'));
  test::write_text(dir + "/s.toml", "[volume]\nsource = \"v.raw\"\ndims = [32, 32, 32]\ntype = \"uint8\"\n"
                                    "[classification]\nopacity = [[0, 0.0], [40, 0.0], [255, 0.2]]\n"
                                    "[shading]\nlights = [{direction = [1, 1, 0]}]\nmode = \"table\"\n"
                                    "normal_bits = 10\n");
  const auto first = test::run_command(pwsim_cmd("render --scene " + dir + "/s.toml --view 10,20,30 --set render.halo=2 "
                                                 "--set volume.threshold=0.3 --dump-scene"));
  ASSERT_EQ(first.exit_status, 0) << first.err;
  EXPECT_NE(first.out.find("halo = 2\n"), std::string::npos) << first.out;
  EXPECT_NE(first.out.find("slack = 4\n"), std::string::npos) << first.out;
  EXPECT_NE(first.out.find("rotation_deg = [10.0, 20.0, 30.0]\n"), std::string::npos) << first.out;
  EXPECT_NE(first.out.find("threshold = 0.3\n"), std::string::npos) << first.out;
  EXPECT_NE(first.out.find("source = \"" + dir + "/v.raw\"\n"), std::string::npos) << first.out;
  EXPECT_NE(first.out.find("ambient = 0.2\n"), std::string::npos) << first.out;
  EXPECT_NE(first.out.find("mode = \"table\"\n"), std::string::npos) << first.out;
  EXPECT_NE(first.out.find("normal_bits = 10\n"), std::string::npos) << first.out;
  // Loaded from another folder: the volume path is absolute.
  const std::string other = test::temp_dir("dump-other");
  test::write_text(other + "/dumped.toml", first.out);
  const auto second = test::run_command(pwsim_cmd("render --scene " + other + "/dumped.toml --dump-scene"));
  ASSERT_EQ(second.exit_status, 0) << second.err;
  EXPECT_EQ(second.out, first.out);
  // And it renders (a platform is needed only to run).
  expect_bad_input("render --scene " + other + "/dumped.toml", "--platform");
}

// Start-up: OpenImageIO (about 260 shared libraries) is loaded only by a
// run that reads or writes an image (algorithms/imageio). The dynamic
// loader's own log (LD_DEBUG=libs) names every library it loads.
TEST(CliStartUp, OpenImageIoLoadsOnlyForImages) {
  const std::string platform = test::source_path("platforms/mp2-4096.xml");
  const std::string dir = test::temp_dir("startup");
  const auto loads_oiio = [](const std::string& args) {
    const auto r = test::run_command("LD_DEBUG=libs " + pwsim_cmd(args));
    EXPECT_EQ(r.exit_status, 0) << args << "\n" << r.err.substr(r.err.size() > 2000 ? r.err.size() - 2000 : 0);
    return r.err.find("libOpenImageIO") != std::string::npos;
  };
  EXPECT_FALSE(loads_oiio("--version"));
  EXPECT_FALSE(loads_oiio("platform --platform " + platform));
  EXPECT_FALSE(loads_oiio("netbench --platform " + test::source_path("platforms/mp1-1024.xml") +
                          " --only xnet --json " + dir + "/n.json"));
  EXPECT_FALSE(loads_oiio("render --platform " + platform + " --volume box64 --report " + dir + "/r.json"));
  EXPECT_TRUE(loads_oiio("render --platform " + platform + " --volume box64 --no-reference --image " + dir + "/i.png"));
}

// `pwsim --version` is answered before the commands' module (and with it
// SimGrid and the ns-3 libraries SimGrid links) is loaded
// (cli/launcher.cpp); every other command loads it. A missing module is a
// one-line internal error, exit 1.
TEST(CliStartUp, VersionLoadsNoSimGrid) {
  const auto loads = [](const std::string& args, const std::string& lib) {
    const auto r = test::run_command("LD_DEBUG=libs " + pwsim_cmd(args));
    EXPECT_EQ(r.exit_status, 0) << args;
    return r.err.find(lib) != std::string::npos;
  };
  EXPECT_FALSE(loads("--version", "libsimgrid"));
  EXPECT_FALSE(loads("--version", "libpwsim_cli"));
  EXPECT_TRUE(loads("variants", "libsimgrid"));
  const auto v = test::run_command(pwsim_cmd("--version"));
  EXPECT_EQ(v.out, std::string(PWSIM_VERSION_FOR_TEST) + "\n");
  // $PWSIM_CLI_MODULE, when set, is the only place tried.
  const auto r = test::run_command("PWSIM_CLI_MODULE=/nonexistent/libpwsim_cli.so " + pwsim_cmd("variants"));
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_EQ(r.out, "");
  EXPECT_NE(r.err.find("pwsim: internal error: cannot load the commands' module: /nonexistent/libpwsim_cli.so"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

// The launcher runs a command once more with malloc on transparent huge
// pages (glibc.malloc.hugetlb=1; 4 KiB page faults cost about 11 us here):
// the loader starts the program twice. Not for --version, and not when
// GLIBC_TUNABLES already names the tunable (=0 turns it off).
TEST(CliStartUp, CommandsRunWithMallocOnHugePages) {
  const auto starts = [](const std::string& env, const std::string& args) {
    const auto r = test::run_command("env -u GLIBC_TUNABLES " + env + " LD_DEBUG=libs " + pwsim_cmd(args));
    EXPECT_EQ(r.exit_status, 0) << args;
    size_t n = 0;
    for (size_t at = r.err.find("initialize program:"); at != std::string::npos;
         at = r.err.find("initialize program:", at + 1))
      ++n;
    return n;
  };
  EXPECT_EQ(starts("", "variants"), 2u);
  EXPECT_EQ(starts("GLIBC_TUNABLES=glibc.malloc.hugetlb=0", "variants"), 1u);
  EXPECT_EQ(starts("GLIBC_TUNABLES=glibc.malloc.check=0", "variants"), 2u); // another tunable: kept, and ours added
  EXPECT_EQ(starts("GLIBC_TUNABLES=glibc.malloc.mmap_threshold=65536", "variants"), 2u); // one of ours named: kept
  EXPECT_EQ(starts("", "--version"), 1u);
}

// Progress on long work: a line on stderr when it is a terminal (here a
// pseudo-terminal from script(1)), nothing when it is not.
TEST(CliProgress, TablesShowProgressOnlyOnATerminal) {
  const std::string args = "tables --platform " + test::source_path("platforms/mp2-4096.xml") +
                           " --volume box64 --variants 0,1 --views 30,20,0";
  const auto tty = test::run_command("script -qec '" + pwsim_cmd(args) + "' /dev/null");
  ASSERT_EQ(tty.exit_status, 0) << tty.err;
  EXPECT_NE(tty.out.find("tables: 2 of 2 frames, "), std::string::npos) << tty.out;
  EXPECT_EQ(tty.out.find(" s<!--"), std::string::npos) << tty.out; // the line is ended before the table
  const auto pipe = test::run_command(pwsim_cmd(args));
  ASSERT_EQ(pipe.exit_status, 0) << pipe.err;
  EXPECT_EQ(pipe.err, "");
}

// Several frames in one process (--variants x --views): one report per
// frame in {"frames": [...]}, each the same as the frame run alone (its
// numbers and its image digest), and the images named per frame.
TEST(CliRender, ManyFramesInOneProcessMatchSingleRuns) {
  const std::string dir = test::temp_dir("many-frames");
  const std::string plat = " --platform " + test::source_path("platforms/mp2-4096.xml") + " --volume box64 ";
  const auto many = test::run_command(pwsim_cmd("render" + plat + "--variants 0,3 --views '30,20,0;45,30,15' "
                                                "--no-reference --report " + dir + "/all.json --image " + dir +
                                                "/f.png"));
  ASSERT_EQ(many.exit_status, 0) << many.err;
  const json all = json::parse(test::read_text(dir + "/all.json"));
  ASSERT_EQ(all["frames"].size(), 4u);
  const auto one = test::run_command(pwsim_cmd("render" + plat + "--variant 3 --view 45,30,15 --no-reference --report " +
                                               dir + "/one.json"));
  ASSERT_EQ(one.exit_status, 0) << one.err;
  const json single = json::parse(test::read_text(dir + "/one.json"));
  const json& last = all["frames"][3];
  EXPECT_EQ(last["variant"], "3");
  // Each frame runs in a child whose engine starts at clock 0, as a lone
  // run's does: the same numbers, bit for bit.
  EXPECT_EQ(last["time_s"], single["time_s"]);
  EXPECT_EQ(last["router"], single["router"]);
  EXPECT_EQ(last["image"]["float_digest"], single["image"]["float_digest"]);
  EXPECT_EQ(last["image"]["file"], dir + "/f-3-3.png");
  EXPECT_TRUE(std::filesystem::exists(dir + "/f-0-0.png"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/f-3-3.exr"));
  // One entry of --views or --variants is still a run of frames: that view
  // and that variant (it was once the scene's view and variant 0), in the
  // list the report promises.
  const auto one_view = test::run_command(pwsim_cmd("render" + plat + "--variants 3 --views 45,30,15 --no-reference "
                                                    "--report " + dir + "/one-entry.json"));
  ASSERT_EQ(one_view.exit_status, 0) << one_view.err;
  const json entry = json::parse(test::read_text(dir + "/one-entry.json"));
  ASSERT_EQ(entry["frames"].size(), 1u);
  EXPECT_EQ(entry["frames"][0]["variant"], "3");
  EXPECT_EQ(entry["frames"][0]["view_deg"], json::parse("[45.0, 30.0, 15.0]"));
  EXPECT_EQ(entry["frames"][0]["time_s"], single["time_s"]);
  expect_bad_input("render" + plat + "--views '30,20;1,2,3'", "--views");
  expect_bad_input("render" + plat + "--variants 0,7", "7");
  expect_bad_input("render" + plat + "--view 1,2,3 --views '1,2,3;4,5,6'", "--view");
}

// --keep-going: a frame pwsim refuses (here pre-compositing, whose kept
// samples do not fit a 16-PE T3D-like copy's 500000 bytes a PE: it needs
// 627736, variants 0 and 5 365592) is listed with its reason and the run
// goes on; the frame after it is the same as run alone (the refused one
// leaves the simulation usable). Without the flag the run stops with exit
// status 2, one line.
TEST(CliRender, KeepGoingListsARefusedFrameAndRunsTheRest) {
  const std::string dir = test::temp_dir("keep-going");
  std::string xml = test::read_text(test::source_path("platforms/t3d-16.xml"));
  const std::string key = "id=\"pe_memory_bytes\" value=\"";
  const auto at = xml.find(key);
  ASSERT_NE(at, std::string::npos);
  xml.replace(at + key.size(), xml.find('"', at + key.size()) - (at + key.size()), "500000");
  test::write_text(dir + "/t3d-16-small.xml", xml);
  const std::string plat = " --platform " + dir + "/t3d-16-small.xml --volume box64 ";
  const auto many = test::run_command(pwsim_cmd("render" + plat + "--variants 0,precomposite,5 --keep-going "
                                                "--no-reference --report " + dir + "/all.json"));
  ASSERT_EQ(many.exit_status, 0) << many.err;
  EXPECT_NE(many.err.find("frame 1 (variant precomposite"), std::string::npos) << many.err;
  EXPECT_NE(many.err.find("1 of 3 frames refused"), std::string::npos) << many.err;
  const json all = json::parse(test::read_text(dir + "/all.json"));
  ASSERT_EQ(all["frames"].size(), 3u);
  EXPECT_EQ(all["frames"][1]["variant"], "precomposite");
  EXPECT_NE(all["frames"][1]["error"].get<std::string>().find("pe_memory_bytes"), std::string::npos);
  EXPECT_FALSE(all["frames"][0].contains("error"));
  const auto one = test::run_command(pwsim_cmd("render" + plat + "--variant 5 --no-reference --report " + dir +
                                               "/one.json"));
  ASSERT_EQ(one.exit_status, 0) << one.err;
  const json single = json::parse(test::read_text(dir + "/one.json"));
  const json& last = all["frames"][2];
  EXPECT_EQ(last["time_s"], single["time_s"]);
  EXPECT_EQ(last["network"], single["network"]);
  EXPECT_EQ(last["image"]["float_digest"], single["image"]["float_digest"]);
  expect_bad_input("render" + plat + "--variants 0,precomposite --no-reference", "pe_memory_bytes");
  // Every frame refused: the list is written, and it is the result (the
  // workflow records configurations that do not fit this way).
  const auto none = test::run_command(pwsim_cmd("render" + plat + "--variants precomposite --views '30,20,0;1,2,3' "
                                                "--keep-going --no-reference --report " + dir + "/none.json"));
  EXPECT_EQ(none.exit_status, 0) << none.err;
  EXPECT_NE(none.err.find("2 of 2 frames refused"), std::string::npos) << none.err;
  EXPECT_EQ(json::parse(test::read_text(dir + "/none.json"))["frames"].size(), 2u);
}

// In one engine a later frame's event dates are a larger clock plus its
// own, rounded otherwise: here the second and third views' times differed
// from their lone runs' in the last digits, and where work stealing met a
// tie it broke the other way (6128 failed steal probes against a lone
// run's 6125, frame 0.002700 s against 0.002713 s,
// cs2-256, brain64). Each frame of --views runs in a child from clock 0,
// so every view's steals and times are its lone run's, bit for bit.
TEST(CliRender, ManyMimdFramesStealAsLoneRuns) {
  const std::string dir = test::temp_dir("mimd-frames");
  const std::string plat = " --platform " + test::source_path("platforms/cs2-256.xml") +
                           " --volume box64 --variant dynamic --no-reference --seed 1 ";
  const std::vector<std::string> views{"30,20,0", "45,30,15", "10,60,5"};
  const auto many = test::run_command(pwsim_cmd("render" + plat + "--views '30,20,0;45,30,15;10,60,5' --report " +
                                                dir + "/all.json"));
  ASSERT_EQ(many.exit_status, 0) << many.err;
  const json all = json::parse(test::read_text(dir + "/all.json"));
  ASSERT_EQ(all["frames"].size(), views.size());
  for (size_t k = 0; k < views.size(); ++k) {
    const auto one = test::run_command(pwsim_cmd("render" + plat + "--view " + views[k] + " --report " + dir +
                                                 "/one.json"));
    ASSERT_EQ(one.exit_status, 0) << one.err;
    const json single = json::parse(test::read_text(dir + "/one.json"));
    const json& f = all["frames"][k];
    EXPECT_GT(single["load_balancing"]["steals"].get<uint64_t>(), 0u) << views[k]; // the case is one of stealing
    EXPECT_EQ(f["load_balancing"], single["load_balancing"]) << views[k];
    EXPECT_EQ(f["time_s"], single["time_s"]) << views[k];
    EXPECT_EQ(f["image"]["float_digest"], single["image"]["float_digest"]) << views[k];
  }
}

// A platform of more PEs than pwsim can number (a 65536 x 65536 grid:
// 2^32) is refused by the platform validation, the same one line and exit
// 2 from every command and fidelity; it used to be a segfault in SimGrid's
// engine (the lean X-net's host count wrapped to 0) or "SimGrid refused the
// platform: stoi". A file whose top zone takes the name of the lean X-net's
// zone of PE hosts is SimGrid's refusal, exit 2, not a crash.
TEST(CliHostilePlatform, PeCountsBeyondTwoToThe31AreOneLineFromEveryCommand) {
  const std::string dir = test::temp_dir("cli_huge_pe_count");
  std::string t = test::read_text(test::source_path("platforms/mp2-4096.xml"));
  const auto set = [&t](const std::string& from, const std::string& to) {
    const auto at = t.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    t.replace(at, from.size(), to);
  };
  set("id=\"pe_count\" value=\"4096\"", "id=\"pe_count\" value=\"4294967296\"");
  set("id=\"pe_rows\" value=\"64\"", "id=\"pe_rows\" value=\"65536\"");
  set("id=\"pe_cols\" value=\"64\"", "id=\"pe_cols\" value=\"65536\"");
  set("id=\"router_channels\" value=\"256\"", "id=\"router_channels\" value=\"268435456\"");
  set("radical=\"0-4095\"", "radical=\"0-4294967295\"");
  set("radical=\"0-255\"", "radical=\"0-268435455\"");
  const std::string huge = dir + "/huge.xml";
  test::write_text(huge, t);
  const std::string want = "huge.xml:33: property 'pe_count' = '4294967296' is more than 2147483648 (2^31) PEs";
  for (const std::string args :
       {"render --volume box64 --no-reference --ignore-host-memory", "render --volume box64 --host-memory -1",
        "render --volume box64 --no-reference --ignore-host-memory --fidelity reference", "platform", "netbench",
        "tables --volume box64", "render --volume box64 --machine pe_memory_bytes=131072 --ignore-host-memory"})
    expect_bad_input(args + " --platform " + huge, want);

  std::string dup = test::read_text(test::source_path("platforms/mp2-4096.xml"));
  dup.replace(dup.find("<zone id=\"mp2-4096\""), 19, "<zone id=\"xnet-pes\"");
  test::write_text(dir + "/dup.xml", dup);
  expect_bad_input("render --volume box64 --no-reference --platform " + dir + "/dup.xml",
                   "dup.xml: SimGrid refused the platform: Refusing to create a second NetZone called 'xnet-pes'");
}
