// Unit and closed-form tests for numbers that one-line mutations changed
// without failing a unit test (tools/mutations.txt names each mutation and
// the test meant to catch it): the lean X-net under a --machine change, a
// MIMD clock change's link latency, the host-memory estimates of the MIMD
// family and of an octree frame, and PSNR as a function of RMSE.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <simgrid/s4u/Host.hpp>

#include "harness.hpp"
#include "image.hpp"
#include "lean_xnet.hpp"
#include "machine_change.hpp"
#include "platform_spec.hpp"
#include "simulation.hpp"

using namespace pwsim;
using nlohmann::json;

namespace {

std::string pwsim_cmd(const std::string& args) { return std::string(PWSIM_BINARY) + " " + args; }
std::string platform(const std::string& name) { return test::source_path("platforms/" + name + ".xml"); }

std::string g17(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

// `pwsim render ... --report FILE`, the report parsed.
json render_report(const std::string& args, const std::string& name) {
  const std::string out = test::temp_dir("survivors_render") + "/" + name + ".json";
  const auto r = test::run_command(pwsim_cmd("render " + args + " --report " + out));
  EXPECT_EQ(r.exit_status, 0) << args << "\n" << r.err;
  return json::parse(test::read_text(out));
}

// A NRRD header of `sizes` bytes whose data file holds one byte: the
// admission's estimate comes out before the (failing) read of the voxels.
std::string header_without_voxels(const std::string& dir, const std::string& sizes) {
  test::write_text(dir + "/one_byte.raw", "x");
  const std::string path = dir + "/volume.nhdr";
  test::write_text(path, "NRRD0004\ntype: unsigned char\ndimension: 3\nsizes: " + sizes +
                             "\nencoding: raw\ndata file: one_byte.raw\n");
  return path;
}

// The bytes of host memory the refusal says the run needs ("needs about N
// bytes of host memory (estimate for variant V"), or -1 when it says none.
long long estimate_in(const std::string& err, const std::string& variant) {
  const std::string head = "needs about ", tail = " bytes of host memory (estimate for variant " + variant + ",";
  const size_t at = err.find(head);
  if (at == std::string::npos)
    return -1;
  const size_t end = err.find(tail, at);
  if (end == std::string::npos)
    return -1;
  return std::stoll(err.substr(at + head.size(), end - at - head.size()));
}

} // namespace

// The fast fidelity renders on the lean X-net (model/lean_xnet.hpp), a
// platform file written from the one SimGrid loads: with --machine, the
// changed copy. Both fidelities give the same simulated times by
// construction (docs/model.md, "Fidelities"): the same schedule, each step
// timed by SimGrid, the fast one by a representative flow. So under a
// change of the router's (or the X-net's) bandwidth the fast frame equals
// the reference frame, to 1e-9 relative (the bound of LeanXnet and
// Variant0.FidelitiesAgreeOnAFrame: event-date rounding over some ten
// thousand steps; bench_fidelity measured 1.7e-12 at most), counts exactly.
// A lean X-net written from the unchanged file would keep the file's router
// (box64 v5 on the MP-1: 0.146 s against 0.123 s at 4 times the router's
// bandwidth), far outside the tolerance. Each change is checked to move
// what it should (the router's the frame by more than 10 %, 16 % here; the X-net's the
// halo exchange of the set-up, 0.654 s -> 0.651 s, by more than 0.1 %: here
// the frame's X-net time is not bandwidth-bound), so the comparison is not
// of two unchanged frames. (A change at or before the X-net's cluster, such
// as xnet.bw, moves that cluster's line in the copy: from the unchanged file
// the lean X-net would not be made and the whole copy loaded instead, which
// MadeFromTheChangedCopy sees; the router's cluster follows the X-net's, so
// its change shows the mistake in the frame.)
void expect_fast_is_reference_under(const std::string& change, const std::string& moved, double by) {
  SCOPED_TRACE(change);
  const std::string common = "--platform " + platform("mp1-1024") + " --volume box64 --variant 5 --no-reference";
  const json unchanged = render_report(common + " --fidelity fast", "unchanged");
  const json fast = render_report(common + " --fidelity fast" + change, "fast");
  const json reference = render_report(common + " --fidelity reference" + change, "reference");
  ASSERT_TRUE(fast["time_s"].is_object());
  ASSERT_TRUE(reference["time_s"].is_object());
  EXPECT_EQ(fast["fidelity"], "fast");
  EXPECT_EQ(reference["fidelity"], "reference");
  int compared = 0;
  for (const auto& [k, v] : reference["time_s"].items()) {
    if (!v.is_number())
      continue;
    ASSERT_TRUE(fast["time_s"].contains(k)) << k;
    EXPECT_NEAR(fast["time_s"][k].get<double>(), v.get<double>(), 1e-9 * std::fabs(v.get<double>())) << k;
    ++compared;
  }
  EXPECT_GE(compared, 4); // rotation, compositing, total and the set-up at least
  EXPECT_EQ(fast["router"], reference["router"]);
  EXPECT_EQ(fast["xnet"], reference["xnet"]);
  const double before = unchanged["time_s"][moved].get<double>(), after = fast["time_s"][moved].get<double>();
  EXPECT_LT(after, (1 - by) * before) << "the change did not reach time_s." << moved;
}

TEST(LeanXnetMachineChange, FastFrameUnderARouterChangeIsTheReferenceFrame) {
  const auto spec = PlatformSpec::load(platform("mp1-1024"));
  expect_fast_is_reference_under(" --machine router.bw=" + g17(4 * spec.router().bw_Bps) + "Bps", "total", 0.1);
}

TEST(LeanXnetMachineChange, FastFrameUnderAnXnetChangeIsTheReferenceFrame) {
  const auto spec = PlatformSpec::load(platform("mp1-1024"));
  expect_fast_is_reference_under(" --machine xnet.bw=" + g17(4 * spec.xnet().bw_Bps) + "Bps", "preprocessing", 1e-3);
}

// Under either change the fast fidelity's platform is the lean X-net
// itself (its stand-in hosts exist), not the whole copy it falls back to
// when the X-net's cluster cannot be reduced: the two tests above compare
// the lean X-net's frame, not the whole file's, with the reference.
TEST(LeanXnetMachineChange, MadeFromTheChangedCopy) {
  const std::string mp1 = platform("mp1-1024");
  const auto base = PlatformSpec::load(mp1);
  for (const std::string& change : std::vector<std::string>{"router.bw=" + g17(4 * base.router().bw_Bps) + "Bps",
                                   "xnet.bw=" + g17(4 * base.xnet().bw_Bps) + "Bps"}) {
    const std::string got = test::run_isolated([&] {
      const PlatformSpec spec = load_platform(mp1, {change});
      SimulationOptions so;
      so.lean_xnet = true;
      Simulation sim(spec, so);
      const auto* rep = simgrid::s4u::Host::by_name_or_null(lean_xnet_stand_in(sim.spec(), 0));
      return std::string(rep ? "lean" : "whole");
    });
    EXPECT_EQ(got, "lean") << change;
  }
}

// A MIMD clock change carries the link latency: the generator writes each
// cluster's lat (and loopback_lat) as hop_latency_cycles / clock_hz, so a
// faster clock shortens a hop in seconds. The loaded file follows that
// closed form to 1e-15 relative (the copy writes 17 digits: a double's
// round trip; the shipped files carry 12 digits, hence 1e-11 for them).
TEST(MimdClockChange, LinkLatencyIsHopCyclesOverTheNewClock) {
  for (const char* name : {"t3d-256", "cs2-256", "t3d-16"}) {
    const std::string path = platform(name);
    const auto base = PlatformSpec::load(path);
    ASSERT_TRUE(base.mimd()) << name;
    const double hops = base.real("hop_latency_cycles"), clock0 = base.real("clock_hz");
    EXPECT_NEAR(base.network().lat_s, hops / clock0, 1e-11 * hops / clock0) << name;
    const double clock = 3 * clock0;
    const auto fast = load_platform(path, {"clock_hz=" + g17(clock)});
    EXPECT_EQ(fast.real("clock_hz"), clock) << name;
    EXPECT_NEAR(fast.network().lat_s, hops / clock, 1e-15 * hops / clock) << name;
    EXPECT_NEAR(fast.network().speed_flops, clock, 1e-9 * clock) << name;
    // The loopback link (both PEs of a T3D node) follows as well.
    // (The T3D files have one; the CS-2's fat tree has none.)
    if (test::read_text(path).find("loopback_lat=") != std::string::npos) {
      const std::string text = test::read_text(fast.load_path());
      EXPECT_NE(text.find("loopback_lat=\"" + g17(hops / clock) + "s\""), std::string::npos) << name;
    } else {
      EXPECT_EQ(std::string(name), "cs2-256");
    }
    std::filesystem::remove(fast.load_path());
  }
}

// The same change as it is run: netbench's pairs on the T3D (both PEs of a
// node, through the loopback) take message_overhead_cycles / clock + the
// loopback latency hop_latency_cycles / clock + B / link bandwidth, with the
// new clock in both cycle terms (the bandwidth is the link's, not the
// clock's). 1e-9 relative: MimdNetbench's bound (event-date rounding). A
// latency left at the old clock is 2 / 150e6 - 2 / 450e6 = 8.9e-9 s longer,
// 3e-3 of the row at 64 bytes.
TEST(MimdClockChange, NetbenchPairsFollowTheNewClock) {
  const std::string path = platform("t3d-16");
  const auto base = PlatformSpec::load(path);
  const double clock = 3 * base.real("clock_hz"), B = 64;
  const std::string out = test::temp_dir("survivors_mimd_clock") + "/rows.json";
  const auto r = test::run_command(pwsim_cmd("netbench --platform " + path + " --bytes 64 --json " + out +
                                             " --machine clock_hz=" + g17(clock)));
  ASSERT_EQ(r.exit_status, 0) << r.err;
  double pairs = -1;
  for (const auto& row : json::parse(test::read_text(out)))
    if (row["pattern"] == "pairs")
      pairs = row["simulated_s"].get<double>();
  const double expect = base.real("message_overhead_cycles") / clock + base.real("hop_latency_cycles") / clock +
                        B / base.real("link_bandwidth_Bps");
  EXPECT_NEAR(pairs, expect, 1e-9 * expect);
}

// The host-memory estimate (algorithms/run/admission.cpp) is 48 MB for the
// process plus the family's bytes: MIMD 64 KB a PE (an actor's stack) and
// 120 bytes a voxel for variant 0, 80 for an octree variant; SIMD octree
// frames beside the ray caster 80 bytes a voxel and, on the lean X-net, 1.8
// KB a PE. Exact integers (the refusal prints them).
TEST(HostMemoryClosedForm, MimdAndOctreeEstimatesArePinned) {
  const std::string dir = test::temp_dir("survivors_host");
  const std::string vol = header_without_voxels(dir, "64 64 64");
  const long long voxels = 64 * 64 * 64;
  const auto refusal = [&](const std::string& plat, const std::string& extra) {
    const auto r = test::run_command(
        pwsim_cmd("render --platform " + platform(plat) + " --volume " + vol + " --host-memory 50000000 " + extra));
    EXPECT_EQ(r.exit_status, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    return r.err;
  };
  // t3d-256: 256 PEs.
  const std::string m0 = refusal("t3d-256", "--no-reference --variant 0");
  EXPECT_EQ(estimate_in(m0, "0"), 48'000'000LL + 256 * 64'000LL + voxels * 120) << m0; // 95841280
  const std::string m5 = refusal("t3d-256", "--no-reference --variant 5");
  EXPECT_EQ(estimate_in(m5, "5"), 48'000'000LL + 256 * 64'000LL + voxels * 80) << m5; // 85355520
  // mp2-4096, variant 5 with the ray caster (not a lone frame): 80 a voxel.
  const std::string s5 = refusal("mp2-4096", "--variant 5");
  EXPECT_EQ(estimate_in(s5, "5"), 48'000'000LL + 4096 * 1'800LL + voxels * 80) << s5; // 76344320
}

// PSNR of 8-bit images is 20 log10(255 / RMSE) (RMSE in 0..255 units; 10
// log10 of the squared ratio). Made-up images with known RMSE: one pixel of
// four 51 levels off gives RMSE sqrt(51^2 / 4) = 25.5 and PSNR 20 dB; all
// four 1 level off, RMSE 1 and PSNR 48.13 dB. The values are exact in
// floating point up to the log (1e-12 dB).
TEST(PsnrOfRmse, EightBitPsnrIsTwentyLogOfPeakOverRmse) {
  Image black(2, 2), one(2, 2), all(2, 2);
  for (uint32_t y = 0; y < 2; ++y)
    for (uint32_t x = 0; x < 2; ++x) {
      black.set(x, y, 0.0f, 1.0f);
      all.set(x, y, 1.0f / 255.0f, 1.0f);
    }
  one = black;
  one.set(1, 0, 51.0f / 255.0f, 1.0f);
  const ImageComparison c = compare_images(black, one);
  EXPECT_DOUBLE_EQ(c.rmse_8bit, 25.5);
  EXPECT_NEAR(c.psnr_8bit_db, 20.0, 1e-12);
  const ImageComparison d = compare_images(all, black);
  EXPECT_DOUBLE_EQ(d.rmse_8bit, 1.0);
  EXPECT_NEAR(d.psnr_8bit_db, 20 * std::log10(255.0), 1e-12); // 48.13 dB
  EXPECT_TRUE(std::isinf(compare_images(one, one).psnr_8bit_db)); // identical: no noise
}

// tables' rows carry RMSE and PSNR averaged over the views: PSNR is 20
// log10(255 / RMSE) of the averaged RMSE (cli/tables_cmd.cpp row_json), to
// 1e-9 relative (the JSON's 17 digits; the log's rounding).
TEST(PsnrOfRmse, TablesRowsPsnrIsTwentyLogOfPeakOverTheirRmse) {
  const std::string dir = test::temp_dir("survivors_tables");
  const auto r = test::run_command(pwsim_cmd("tables --platform " + platform("mp2-4096") +
                                             " --volume box64 --variants 0,5 --views 30,20,0 --json " + dir +
                                             "/t.json"));
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const json rows = json::parse(test::read_text(dir + "/t.json"))["rows"];
  ASSERT_EQ(rows.size(), 2u);
  int checked = 0;
  for (const auto& row : rows)
    for (const char* against : {"raycaster", "variant0"}) {
      const json& rmse = row[std::string("rmse_vs_") + against];
      if (!rmse.is_number() || rmse.get<double>() <= 0)
        continue;
      const double expect = 20 * std::log10(255.0 / rmse.get<double>());
      EXPECT_NEAR(row[std::string("psnr_db_vs_") + against].get<double>(), expect, 1e-9 * expect)
          << row["variant"] << " " << against;
      ++checked;
    }
  EXPECT_GE(checked, 2) << "no row with an RMSE above 0: nothing tied PSNR to it";
}
