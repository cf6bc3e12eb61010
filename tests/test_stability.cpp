// Numerical stability on stiff and extreme inputs, SimGrid's own precision,
// and determinism (docs/stability.md). Each case states the property it checks.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "compositing.hpp"
#include "geometry.hpp"
#include "harness.hpp"
#include "raycast.hpp"
#include "render.hpp"

using namespace pwsim;
using nlohmann::json;

namespace {

// Renders variant 0 against the ray caster for a scene; returns the
// comparison and whether any pixel is NaN or infinite.
json check_scene(const Scene& sc, const std::string& platform = "platforms/mp2-4096.xml") {
  return json::parse(test::run_isolated([&] {
    Simulation sim(test::source_path(platform));
    RenderRequest req;
    req.scene = sc;
    const auto out = render(sim, req);
    bool finite = true;
    double ref_max = 0, sum_c = 0, ref_sum_c = 0;
    for (uint32_t y = 0; y < out.image.height(); ++y)
      for (uint32_t x = 0; x < out.image.width(); ++x) {
        finite &= std::isfinite(out.image.c(x, y)) && std::isfinite(out.image.a(x, y));
        ref_max = std::max({ref_max, double(out.reference.c(x, y)), double(out.reference.a(x, y))});
        sum_c += out.image.c(x, y);
        ref_sum_c += out.reference.c(x, y);
      }
    return json{{"max_abs", out.report["image"]["max_abs_diff_float_vs_reference"]},
                {"finite", finite},
                {"ref_max", ref_max},
                {"sum_c", sum_c},
                {"ref_sum_c", ref_sum_c},
                {"time", out.report["time_s"]["total"]}}
        .dump();
  }));
}

Scene ball(double opacity) {
  Scene s;
  s.volume_source = "ball64";
  s.opacity.points = {{0, 0.0}, {1, opacity}, {255, opacity}};
  s.view_deg = {45, 45, 0};
  return s;
}

// Variant 0 against the ray caster: float against double accumulation,
// measured at most 1.8e-7 over the stability cases (docs/stability.md), so
// 1e-6 (was 1e-4, 500 times the measured error); and
// not a black pair of images: the ray caster's brightest value is above
// 0.01 and the image sums agree to 1e-5 relative.
void expect_like_raycaster(const json& r, const std::string& what) {
  EXPECT_TRUE(r["finite"].get<bool>()) << what;
  EXPECT_LE(r["max_abs"].get<double>(), 1e-6) << what;
  EXPECT_GT(r["ref_max"].get<double>(), 0.01) << what;
  EXPECT_NEAR(r["sum_c"].get<double>(), r["ref_sum_c"].get<double>(), 1e-5 * r["ref_sum_c"].get<double>()) << what;
}

} // namespace

TEST(Stability, OpacityAtTheEndsOfItsRange) {
  // Property: matches the ray caster and no NaN/Inf, for opacities 0,
  // 1e-7, 1 - 1e-7 and 1 (long products of 1 - a at a = 1 - 1e-7 and
  // exactly 0 transmittance at a = 1). The bounds are set against each
  // image's own signal (the old 1e-4 for all four passed a black frame at
  // 1e-7, where the brightest pixel is 4.3e-6):
  // - 0: both images exactly black (measured 0, 0);
  // - 1e-7: the ball is about 43 samples deep, brightest pixel 4.28e-6;
  //   float against double differs by 4.6e-13 (measured): bound 1e-10,
  //   4e4 times below the signal; guard: brightest reference pixel > 4e-6;
  // - 1 - 1e-7 and 1: measured 1.8e-7 and 1.2e-7 (float rounding of
  //   values up to 1): bound 1e-6; guard: reference image sum > 1000
  //   (measured 1039), and the image sums agree to 1e-6 relative.
  struct Case {
    double opacity, bound, ref_max_at_least;
  };
  for (const Case& c : {Case{0.0, 0.0, 0.0}, Case{1e-7, 1e-10, 4e-6}, Case{1 - 1e-7, 1e-6, 0.99}, Case{1.0, 1e-6, 0.99}}) {
    const json r = check_scene(ball(c.opacity));
    const double a = c.opacity;
    EXPECT_TRUE(r["finite"].get<bool>()) << a;
    std::printf("opacity %.8g: max |diff| %.3g, reference max %.3g, sum C %.6g (reference %.6g)\n", a,
                r["max_abs"].get<double>(), r["ref_max"].get<double>(), r["sum_c"].get<double>(),
                r["ref_sum_c"].get<double>());
    EXPECT_LE(r["max_abs"].get<double>(), c.bound) << a;
    if (a == 0.0) {
      EXPECT_EQ(r["ref_max"].get<double>(), 0.0);
      EXPECT_EQ(r["sum_c"].get<double>(), 0.0);
      continue;
    }
    EXPECT_GT(r["ref_max"].get<double>(), c.ref_max_at_least) << a;
    if (a > 0.5) {
      EXPECT_GT(r["ref_sum_c"].get<double>(), 1000.0) << a;
    }
    EXPECT_NEAR(r["sum_c"].get<double>(), r["ref_sum_c"].get<double>(), 1e-6 * r["ref_sum_c"].get<double>()) << a;
  }
}

TEST(Stability, ViewsAtAndNearRightAngles) {
  // Property: the assignment stays a permutation and the image matches the
  // ray caster at exactly 0, 90, 180, 45 degrees and within 1e-9 of them.
  for (double base : {0.0, 90.0, 180.0, 45.0})
    for (double eps : {0.0, 1e-9, -1e-9}) {
      const Vec3 v{base + eps, 0, 0};
      const Assignment a = make_assignment({64, 64, 64}, v);
      std::vector<uint8_t> seen(a.ss_of_voxel.size(), 0);
      for (uint32_t s : a.ss_of_voxel)
        ASSERT_FALSE(seen[s]++) << base + eps;
    }
  for (double deg : {90.0, 90.0 + 1e-9, 180.0 - 1e-9}) {
    Scene s = ball(0.1);
    s.volume_source = "box64";
    s.view_deg = {0, deg, 0};
    expect_like_raycaster(check_scene(s), "view 0," + std::to_string(deg) + ",0");
  }
}

TEST(Stability, TreeAndSequentialCompositingDifferOnlyByRounding) {
  // The project's compositing code (algorithms/core/compositing.hpp), as
  // the SIMD and MIMD programs call it: a ray of `len` samples is cut into
  // B z-blocks of len / B samples, each block is composited front to back
  // by composite_columns (one PE's work), then the blocks are combined in
  // the binary tree of composite_tree (machine_kernels.cpp: at span 1, 2,
  // 4, ... block b with b mod 2 span = span is combined into b - span with
  // combine_columns). Against the same samples composited sequentially in
  // double (the ray caster's accumulation). Bound: |float - double| <= 4 x
  // eps_float x len for samples in [0, 1] (each over step adds at most a
  // few roundings of a value <= 1); measured well inside it.
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const double eps = std::numeric_limits<float>::epsilon();
  double worst = 0, worst_tree_vs_seq = 0;
  uint64_t cases = 0;
  for (uint32_t len : {2u, 8u, 64u, 256u, 1024u}) {
    for (int trial = 0; trial < 50; ++trial) {
      std::vector<SampleRecord> ray(len);
      for (uint32_t z = 0; z < len; ++z)
        ray[z] = {u(rng), u(rng) * (trial % 2 ? 0.05f : 1.0f), z};
      double dc = 0, da = 0;
      for (const SampleRecord& smp : ray) {
        dc += (1 - da) * double(smp.opacity) * double(smp.intensity);
        da += (1 - da) * double(smp.opacity);
      }
      const auto composite = [&](uint32_t blocks) {
        Layout L;
        L.sub = {1, 1, len / blocks};
        std::vector<std::vector<ColumnCA>> col(blocks);
        for (uint32_t b = 0; b < blocks; ++b) {
          const std::vector<SampleRecord> part(ray.begin() + b * L.sub[2], ray.begin() + (b + 1) * L.sub[2]);
          col[b] = composite_columns(L, part, 1.0, nullptr);
        }
        for (uint32_t span = 1; span < blocks; span *= 2)
          for (uint32_t b = span; b < blocks; b += 2 * span)
            combine_columns(col[b - span], col[b], 1.0);
        return col[0][0];
      };
      const ColumnCA seq = composite(1);
      const double bound = 4.0 * eps * len;
      for (uint32_t blocks = 1; blocks <= len && blocks <= 64; blocks *= 2) {
        const ColumnCA tree = composite(blocks);
        EXPECT_LE(std::fabs(tree.c - dc), bound) << len << " " << blocks;
        EXPECT_LE(std::fabs(tree.a - da), bound) << len << " " << blocks;
        worst = std::max({worst, std::fabs(tree.c - dc) / (eps * len), std::fabs(tree.a - da) / (eps * len)});
        worst_tree_vs_seq = std::max(worst_tree_vs_seq, std::fabs(double(tree.c) - seq.c) / (eps * len));
        ++cases;
      }
      // Not a vacuous pass: the ray's opacity is over 100 times the bound,
      // so a black result or a dropped term is far outside it.
      EXPECT_GT(da, 100 * 4.0 * eps * len) << len;
      // Early termination at t = 0.5: composite_columns stops once the
      // column's opacity reaches t, so a ray that ends above t stops at or
      // above t and not above the whole ray's opacity.
      Layout L1;
      L1.sub = {1, 1, len};
      const ColumnCA ert = composite_columns(L1, ray, 0.5, nullptr)[0];
      if (da >= 0.5 + bound) {
        EXPECT_GE(ert.a, 0.5f) << len;
        EXPECT_LE(ert.a, da + bound) << len;
      }
    }
  }
  EXPECT_GT(cases, 1000u);
  std::printf("compositing (composite_columns + combine_columns, 1 to 64 blocks) vs double sequential: worst "
              "|diff| = %.3f x eps_float x length; tree vs float sequential %.3f\n",
              worst, worst_tree_vs_seq);
}

TEST(SimGridPrecision, FrameTimeUnchangedWhenPrecisionsAreTightened) {
  // Property: tightening maxmin/precision and surf/precision 100 times
  // moves the simulated frame time by less than 1e-9 relative (every event
  // is >= one 80 ns cycle, 80 times the default 1e-9 s precision).
  const auto frame = [&](std::vector<std::string> cfg) {
    return json::parse(test::run_isolated([&] {
      SimulationOptions so;
      so.simgrid_cfg = cfg;
      Simulation sim(test::source_path("platforms/mp2-4096.xml"), so);
      RenderRequest req;
      req.scene.volume_source = "box64";
      req.scene.view_deg = {30, 20, 0};
      req.compare_with_raycaster = false;
      return render(sim, req).report["time_s"].dump();
    }));
  };
  const json a = frame({});
  const json b = frame({"maxmin/precision:1e-7", "surf/precision:1e-11"});
  const double ta = a["total"], tb = b["total"];
  EXPECT_NEAR(tb, ta, 1e-9 * ta);
}

TEST(SimGridPrecision, NanosecondAndSecondEventsAddUp) {
  // Property: a run mixing one-cycle (80 ns) operations with a 10^8-cycle
  // (8 s) one: every operation lasts its closed form within 1e-12 s (a
  // duration is a difference of dates near 8 s, whose doubles are 1e-15 s
  // apart; the events are 80 times SimGrid's 1 ns precision), and they add
  // up to the clock.
  const json out = json::parse(test::run_isolated([&] {
    Simulation sim(test::source_path("platforms/mp2-4096.xml"));
    json j = json::array();
    double start = 0, end = 0;
    sim.run([&](Machine& m) {
      start = m.now_s();
      for (uint64_t c : {uint64_t{1}, uint64_t{100000000}, uint64_t{1}, uint64_t{3}})
        j.push_back({{"cycles", c}, {"s", m.compute_all(c).simulated_s}});
      j.push_back({{"xnet", 1}, {"s", m.xnet_shift(Dir::E, 1, 4).simulated_s}});
      end = m.now_s();
    });
    return json{{"ops", j}, {"span", end - start}}.dump();
  }));
  const double period = 80e-9;
  double sum = 0;
  for (const auto& o : out["ops"]) {
    sum += o["s"].get<double>();
    if (o.contains("cycles")) {
      EXPECT_NEAR(o["s"].get<double>(), o["cycles"].get<double>() * period, 1e-12);
    }
  }
  EXPECT_NEAR(out["span"].get<double>(), sum, 1e-12);
}

TEST(Determinism, SameInputsSameBytes) {
  // Property: two runs give byte-identical PNG and EXR images and reports
  // that differ only in wall-clock fields and the output files' names
  // (rerun.command_line). (pwsim has no parallel execution option:
  // SimGrid's raw contexts, one controller actor.)
  const std::string dir = test::temp_dir("det");
  std::string reports[2];
  for (int i = 0; i < 2; ++i) {
    const std::string stem = dir + "/run" + std::to_string(i);
    const auto r = test::run_command(std::string(PWSIM_BINARY) + " render --platform " +
                                     test::source_path("platforms/mp2-4096.xml") +
                                     " --volume brain64 --variant 5 --view 30,20,10 --image " + stem + ".png --report " +
                                     stem + ".json");
    ASSERT_EQ(r.exit_status, 0) << r.err;
    json rep = json::parse(test::read_text(stem + ".json"));
    rep.erase("wall_s");
    rep["raycaster"].erase("wall_s");
    rep["raycaster"].erase("samples_per_s");
    rep["image"].erase("file");
    rep["image"].erase("float_file");
    rep["rerun"].erase("command_line"); // it names the output files
    reports[i] = rep.dump();
  }
  EXPECT_EQ(reports[0], reports[1]);
  // (Compared as booleans: a failure must not print the binary files.)
  EXPECT_TRUE(test::read_text(dir + "/run0.png") == test::read_text(dir + "/run1.png"));
  EXPECT_TRUE(test::read_text(dir + "/run0.exr") == test::read_text(dir + "/run1.exr"));
}

namespace {

std::string raw_scene(const std::string& dir, const Dims& d, uint8_t value, double threshold) {
  std::string data(uint64_t{d[0]} * d[1] * d[2], static_cast<char>(value));
  test::write_text(dir + "/v.raw", data);
  const std::string scene = dir + "/s.toml";
  test::write_text(scene, "[volume]\nsource = \"v.raw\"\ndims = [" + std::to_string(d[0]) + ", " + std::to_string(d[1]) +
                              ", " + std::to_string(d[2]) + "]\ntype = \"uint8\"\nthreshold = " +
                              std::to_string(threshold) + "\n[view]\nrotation_deg = [30.0, 20.0, 10.0]\n");
  return scene;
}

} // namespace

TEST(Stability, EmptyFullNonCubicAndThresholdExtremes) {
  // Properties: all-empty volume -> a black image and no NaN; all-full
  // volume -> matches the ray caster; a non-cubic volume (64 x 32 x 128,
  // divisible by the 16^3 blocks) matches the ray caster; thresholds 0 and
  // 255 with the octree variants: 255 leaves no node (black image), 0 keeps
  // every non-zero voxel.
  const std::string dir = test::temp_dir("extreme");
  struct Case {
    Dims dims;
    uint8_t value;
    double threshold;
    std::string variant;
    bool black;
  };
  const std::vector<Case> cases{{{64, 64, 64}, 0, 0, "0", true},    {{64, 64, 64}, 255, 0, "0", false},
                                {{64, 32, 128}, 200, 0, "0", false}, {{64, 64, 64}, 200, 255, "5", true},
                                {{64, 64, 64}, 200, 0, "3", false}};
  for (const auto& c : cases) {
    const std::string scene = raw_scene(dir, c.dims, c.value, c.threshold);
    const auto r = test::run_command(std::string(PWSIM_BINARY) + " render --platform " +
                                     test::source_path("platforms/mp2-4096.xml") + " --scene " + scene +
                                     " --variant " + c.variant + " --image " + dir + "/i.png --report " + dir + "/r.json");
    ASSERT_EQ(r.exit_status, 0) << r.err;
    const json rep = json::parse(test::read_text(dir + "/r.json"));
    const Image img = read_float_image(dir + "/i.exr");
    double cmax = 0;
    bool finite = true;
    for (uint32_t y = 0; y < img.height(); ++y)
      for (uint32_t x = 0; x < img.width(); ++x) {
        finite &= std::isfinite(img.c(x, y)) && std::isfinite(img.a(x, y));
        cmax = std::max<double>(cmax, img.c(x, y));
      }
    EXPECT_TRUE(finite) << c.variant;
    if (c.black)
      EXPECT_EQ(cmax, 0.0) << c.variant << " threshold " << c.threshold;
    else if (c.variant == "0")
      EXPECT_LE(rep["image"]["max_abs_diff_float_vs_reference"].get<double>(), 1e-6) << c.dims[2];
    else
      EXPECT_EQ(rep["nodes"]["total"], uint64_t{c.dims[0]} * c.dims[1] * c.dims[2]);
  }
}

TEST(Stability, LargestPlatformMatchesTheRayCaster) {
  // Property: the 16384-PE MP-2 (2 x 2 x 4 sub-volumes for 64^3, halo 2)
  // renders the same image as the ray caster within 1e-6 (float rounding; see expect_like_raycaster).
  Scene s;
  s.volume_source = "ml64";
  s.view_deg = {30, 20, 10};
  expect_like_raycaster(check_scene(s, "platforms/mp2-16384.xml"), "ml64 on 16384 PEs");
}

TEST(Stability, LongRaysThroughOpaqueMaterial) {
  // Property: 128^3 at 45 degrees (rays of 181 samples) through material of
  // opacity 1 - 1e-7: transmittance 1 - A reaches 0 exactly (A rounds to 1
  // in float) instead of sliding through denormals; no NaN or infinity, and
  // the image matches the ray caster within 1e-6 (float rounding; see expect_like_raycaster).
  Scene s;
  s.volume_source = "ball128";
  s.opacity.points = {{0, 0.0}, {1, 1 - 1e-7}, {255, 1 - 1e-7}};
  s.view_deg = {45, 0, 0};
  expect_like_raycaster(check_scene(s), "ball128 at 45 degrees");
}

TEST(Stability, OnePePlatformAndOneVoxelVolume) {
  // Property: on the one-PE platform (platforms/test-1pe.xml) a one-voxel
  // volume and a 16^3 volume render like the ray caster within 1e-6 (float rounding; see expect_like_raycaster).
  const std::string dir = test::temp_dir("onepe");
  for (const Dims& d : {Dims{1, 1, 1}, Dims{16, 16, 16}}) {
    std::string data(uint64_t{d[0]} * d[1] * d[2], '\0');
    for (size_t i = 0; i < data.size(); ++i)
      data[i] = static_cast<char>((i * 37) % 256);
    test::write_text(dir + "/v.raw", data);
    test::write_text(dir + "/s.toml", "[volume]\nsource = \"v.raw\"\ndims = [" + std::to_string(d[0]) + ", " +
                                          std::to_string(d[1]) + ", " + std::to_string(d[2]) +
                                          "]\ntype = \"uint8\"\n[view]\nrotation_deg = [30.0, 20.0, 10.0]\n");
    const auto r = test::run_command(std::string(PWSIM_BINARY) + " render --platform " +
                                     test::source_path("platforms/test-1pe.xml") + " --scene " + dir +
                                     "/s.toml --report " + dir + "/r.json");
    ASSERT_EQ(r.exit_status, 0) << r.err;
    const json rep = json::parse(test::read_text(dir + "/r.json"));
    EXPECT_EQ(rep["platform"]["pes"], 1);
    EXPECT_LE(rep["image"]["max_abs_diff_float_vs_reference"].get<double>(), 1e-6) << d[0];
  }
}

TEST(Stability, VolumesNotDivisibleByThePeGrid) {
  // Property: 60 x 50 x 70 on 4096 PEs (16^3 blocks of 4 x 4 x 5, padded;
  // some blocks hold no voxel) renders like the ray caster within 1e-6 (float rounding; see expect_like_raycaster), with
  // and without pre-compositing.
  const std::string dir = test::temp_dir("nodiv");
  std::string data(60 * 50 * 70, '\0');
  for (size_t i = 0; i < data.size(); ++i)
    data[i] = static_cast<char>((i * 2654435761u) >> 24);
  test::write_text(dir + "/v.raw", data);
  test::write_text(dir + "/s.toml", "[volume]\nsource = \"v.raw\"\ndims = [60, 50, 70]\ntype = \"uint8\"\n"
                                     "[view]\nrotation_deg = [30.0, 20.0, 10.0]\n");
  for (const char* v : {"0", "precomposite"}) {
    const auto r = test::run_command(std::string(PWSIM_BINARY) + " render --platform " +
                                     test::source_path("platforms/mp2-4096.xml") + " --variant " + v + " --scene " +
                                     dir + "/s.toml --report " + dir + "/r.json");
    ASSERT_EQ(r.exit_status, 0) << r.err;
    const json rep = json::parse(test::read_text(dir + "/r.json"));
    EXPECT_EQ(rep["image"]["width"], 60);
    EXPECT_EQ(rep["image"]["height"], 50);
    EXPECT_LE(rep["image"]["max_abs_diff_float_vs_reference"].get<double>(), 1e-6) << v;
  }
}

TEST(Stability, EarlyRayTerminationThresholds) {
  // Termination is per sub-volume segment (the paper: "adaptive
  // termination in the subvolume is a straightforward addition"): a
  // segment stops when its own opacity reaches t, the tree skips what lies
  // behind an opaque front. Properties, for thresholds 0.5, 0.9 and 0.99 on
  // an opaque-ish ball: the image differs from the unterminated one, and
  // from the sequential ray caster terminating at t, by at most 1 - t (what
  // the skipped samples could still add, intensity <= 1); the compositing
  // time does not grow.
  const json out = json::parse(test::run_isolated([&] {
    Simulation sim(test::source_path("platforms/mp2-4096.xml"));
    json j = json::array();
    RenderRequest req;
    req.scene.volume_source = "ball64";
    req.scene.opacity.points = {{0, 0.0}, {1, 0.3}, {255, 0.3}};
    req.scene.view_deg = {30, 20, 10};
    const auto full = render(sim, req);
    for (double t : {0.5, 0.9, 0.99}) {
      req.scene.render.early_termination = t;
      const auto ert = render(sim, req);
      j.push_back({{"t", t}, {"vs_rc", ert.report["image"]["max_abs_diff_float_vs_reference"]},
                   {"vs_full", compare_images(ert.image, full.image).max_abs_diff_float},
                   {"comp", ert.report["time_s"]["compositing"]}, {"comp_full", full.report["time_s"]["compositing"]}});
    }
    return j.dump();
  }));
  for (const auto& r : out) {
    const double t = r["t"];
    EXPECT_LE(r["vs_rc"].get<double>(), 1 - t + 1e-6) << t;
    EXPECT_LE(r["vs_full"].get<double>(), 1 - t + 1e-6) << t;
    EXPECT_LE(r["comp"].get<double>(), r["comp_full"].get<double>()) << t;
  }
  EXPECT_GT(out[0]["vs_full"].get<double>(), 0.0); // termination at 0.5 does change the image
}

// Run by the ctest label `long` only (PaperScaleLongRays256 sets
// PWSIM_LONG=1): the quick suite lists it too and it skips itself there.
TEST(StabilityLong, Rays256AtFortyFiveDegreesThroughOpaqueMaterial) {
  if (!std::getenv("PWSIM_LONG"))
    GTEST_SKIP() << "paper-scale: run with ctest -L long";
  // Property: as LongRaysThroughOpaqueMaterial, at 256^3 on 16384 PEs
  // (rays of 362 samples): no NaN or infinity, matches the ray caster.
  Scene s;
  s.volume_source = "ball256";
  s.opacity.points = {{0, 0.0}, {1, 1 - 1e-7}, {255, 1 - 1e-7}};
  s.view_deg = {45, 0, 0};
  expect_like_raycaster(check_scene(s, "platforms/mp2-16384.xml"), "ball256 at 45 degrees");
}
