// Variant 0 on the simulated MP-2 against the sequential ray caster, and
// proof that the image is made of the values that crossed the network.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "harness.hpp"
#include "machine_kernels.hpp"
#include "layout.hpp"
#include "raycast.hpp"
#include "render.hpp"
#include "variant0.hpp"

using namespace pwsim;
using nlohmann::json;

namespace {

Scene scene_for(const std::string& volume) {
  Scene s;
  s.volume_source = volume;
  return s;
}

const std::vector<Vec3> ten_views{{0, 0, 0},  {45, 0, 0}, {90, 0, 0},   {0, 45, 0},    {0, 90, 0},
                                  {0, 0, 45}, {0, 0, 90}, {30, 20, 10}, {-60, 75, 5}, {130, -40, 200}};

// A frame's request on a built-in volume, without the ray caster.
RenderRequest request(const std::string& volume, const Vec3& view, const std::string& variant = "0") {
  RenderRequest req;
  req.scene = scene_for(volume);
  req.scene.view_deg = view;
  req.variant = variant;
  req.compare_with_raycaster = false;
  return req;
}

// The report of one frame on the 4096-PE MP-2, rendered in a child process.
json report_on_mp2(const RenderRequest& req) {
  return json::parse(test::run_isolated([&] {
    Simulation sim(test::source_path("platforms/mp2-4096.xml"));
    return render(sim, req).report.dump();
  }));
}

// Renders every view with variant 0 and the ray caster in one simulation;
// returns, per view, the comparison.
json verify_volume(const std::string& volume) {
  return json::parse(test::run_isolated([&] {
    Simulation sim(test::source_path("platforms/mp2-4096.xml"));
    const Scene sc = scene_for(volume);
    const Volume vol = load_scene_volume(sc);
    const Layout layout = make_layout(sim.machine().topology(), vol.dims);
    const Classified cls = classify(vol, sc.opacity, sc.intensity, sc.shading);
    json out = json::array();
    for (const auto& view : ten_views) {
      FrameResult fr;
      sim.run([&](Machine& m) { fr = render_variant0(m, layout, cls, view, FrameOptions{}); });
      const Image ref = raycast(cls, view, "trilinear");
      const ImageComparison c = compare_images(fr.image, ref);
      double cmax = 0;
      for (uint32_t y = 0; y < ref.height(); ++y)
        for (uint32_t x = 0; x < ref.width(); ++x)
          cmax = std::max<double>(cmax, ref.c(x, y));
      out.push_back({{"view", view},
                     {"max_abs", c.max_abs_diff_float},
                     {"psnr", std::isfinite(c.psnr_8bit_db) ? c.psnr_8bit_db : 999.0},
                     {"ref_max", cmax}});
    }
    return out.dump();
  }));
}

void expect_matches(const json& rows, const std::string& what) {
  ASSERT_EQ(rows.size(), ten_views.size());
  for (const auto& r : rows) {
    // Float images: samples travel as float32 and are composited in float,
    // the ray caster works in double: measured at most 1.2e-7 (10 views,
    // box64, brain64, Marschner-Lobb; docs/stability.md), bound 1e-6 (was
    // 1e-4, 800 float epsilons, which a dropped faint sample passed).
    EXPECT_LE(r["max_abs"].get<double>(), 1e-6) << what << " view " << r["view"].dump();
    EXPECT_GE(r["psnr"].get<double>(), 60.0) << what << " view " << r["view"].dump();
    // The image is not trivially empty (a blank frame would match too).
    EXPECT_GT(r["ref_max"].get<double>(), 0.05) << what << " view " << r["view"].dump();
  }
}

} // namespace

TEST(Variant0, MatchesRayCasterBox64) { expect_matches(verify_volume("box64"), "box64"); }
TEST(Variant0, MatchesRayCasterBrain64) { expect_matches(verify_volume("brain64"), "brain64"); }
TEST(Variant0, MatchesRayCasterMarschnerLobb64) { expect_matches(verify_volume("ml64"), "ml64"); }

TEST(Variant0, CorruptingOneMessageChangesExactlyItsPixel) {
  const json out = json::parse(test::run_isolated([&] {
    Simulation sim(test::source_path("platforms/mp2-4096.xml"));
    const Scene sc = scene_for("ball64");
    const Volume vol = load_scene_volume(sc);
    const Layout layout = make_layout(sim.machine().topology(), vol.dims);
    const Classified cls = classify(vol, sc.opacity, sc.intensity, sc.shading);
    const Vec3 view{30, 20, 10};
    FrameResult clean, dirty;
    json j;
    sim.run([&](Machine& m) { clean = render_variant0(m, layout, cls, view, FrameOptions{}); });
    // Corrupt the first message of step 40 that carries a visible sample.
    bool done = false;
    uint64_t first_op = UINT64_MAX; // op numbers go on across frames
    sim.machine().set_transit_hook([&](const TransitEvent& e, std::span<std::byte> rec) {
      if (e.label != "sample_send")
        return;
      first_op = std::min(first_op, e.op);
      if (done || e.op != first_op + 40)
        return;
      float f[2];
      uint32_t slot;
      std::memcpy(f, rec.data(), 8);
      std::memcpy(&slot, rec.data() + 8, 4);
      if (f[1] <= 0.01f)
        return;
      const auto pt = layout.point_of(e.dst_pe, slot);
      j["x"] = pt[0];
      j["y"] = pt[1];
      const float bad[2] = {1.0f, 1.0f}; // intensity 1, opacity 1: an opaque white sample
      std::memcpy(rec.data(), bad, 8);
      done = true;
    });
    sim.run([&](Machine& m) { dirty = render_variant0(m, layout, cls, view, FrameOptions{}); });
    json changed = json::array();
    for (uint32_t y = 0; y < vol.dims[1]; ++y)
      for (uint32_t x = 0; x < vol.dims[0]; ++x)
        if (clean.image.c(x, y) != dirty.image.c(x, y) || clean.image.a(x, y) != dirty.image.a(x, y))
          changed.push_back({x, y});
    j["changed"] = changed;
    return j.dump();
  }));
  ASSERT_TRUE(out.contains("x")) << "no visible sample in step 40";
  ASSERT_EQ(out["changed"].size(), 1u) << out.dump();
  EXPECT_EQ(out["changed"][0][0], out["x"]);
  EXPECT_EQ(out["changed"][0][1], out["y"]);
}

// The fast fidelity is exact (docs/model.md, "Fidelities"): a whole frame's
// phases agree with the reference fidelity to 1e-9 relative (event-date
// rounding only; the old bound was 1 %, which a dropped per-pass latency
// would pass). Collisions are not compared: both read the same schedule.
TEST(Variant0, FidelitiesAgreeOnAFrame) {
  const json out = json::parse(test::run_isolated([&] {
    Simulation sim(test::source_path("platforms/mp1-1024.xml"));
    RenderRequest req;
    req.scene = scene_for("box64");
    req.scene.view_deg = {30, 20, 0};
    req.compare_with_raycaster = false;
    req.fidelity = Fidelity::reference;
    const auto a = render(sim, req).report;
    req.fidelity = Fidelity::fast;
    const auto b = render(sim, req).report;
    return json{{"ref", a["time_s"]}, {"fast", b["time_s"]}}.dump();
  }));
  ASSERT_GT(out["ref"]["total"].get<double>(), 0.0);
  for (const auto& [k, v] : out["ref"].items()) {
    if (!v.is_number())
      continue;
    const double r = v.get<double>();
    EXPECT_NEAR(out["fast"][k].get<double>(), r, 1e-9 * std::fabs(r)) << k;
  }
}

// Host threads share a frame's plan (the colouring's halves) and its
// sampling (ranges of PEs, their fetch lists joined in PE order): the
// report and the image are those of one thread, bit for bit, at a view
// whose samples fetch taps from other PEs.
TEST(Variant0, HostThreadsChangeNoNumber) {
  const auto run = [](unsigned threads) {
    return json::parse(test::run_isolated([&] {
      Simulation sim(test::source_path("platforms/mp2-4096.xml"));
      RenderRequest req;
      req.scene = scene_for("brain64");
      req.scene.view_deg = {30, 20, 0};
      req.compare_with_raycaster = false;
      req.host_threads = threads;
      const auto r = render(sim, req).report;
      return json{{"time_s", r["time_s"]}, {"router", r["router"]}, {"image", r["image"]["float_digest"]}}.dump();
    }));
  };
  const json one = run(1);
  ASSERT_GT(one["time_s"]["total"].get<double>(), 0.0);
  ASSERT_GT(one["router"]["neighbour_fetches"].get<double>(), 0.0); // fetch lists to join
  for (unsigned threads : {2u, 3u, 8u})
    EXPECT_EQ(run(threads), one) << threads << " threads";
}

// The octree frames share their per-PE host work (the node steps' sample
// points and values, the octree build, the assignment) with the host
// threads (simd/octree_frame.hpp, FrameTeam): every number and the image
// stay the one thread's. brain64 on 16384 PEs: up to 16384 active PEs a
// node step, so the node steps go in up to 4 parts.
TEST(OctreeVariants, HostThreadsChangeNoNumber) {
  for (const std::string variant : {"5", "dynamic", "precomposite-5"}) {
    const auto run = [&](unsigned threads) {
      return test::run_isolated([&] {
        Simulation sim(test::source_path("platforms/mp2-16384.xml"));
        RenderRequest req = request("brain64", {30, 20, 0}, variant);
        req.host_threads = threads;
        json r = render(sim, req).report;
        r.erase("wall_s");
        return r.dump();
      });
    };
    const std::string one = run(1);
    ASSERT_GT(json::parse(one)["nodes"]["total"].get<double>(), 0.0) << variant;
    for (unsigned threads : {2u, 3u})
      EXPECT_EQ(run(threads), one) << variant << ", " << threads << " threads";
  }
}

// The host's inputs made ahead (on their own thread, while SimGrid loads
// the platform: the CLI's way) give a frame the report it makes alone.
// Variant 0 and precomposite get a VP plan; a lone octree frame builds its
// own octrees, a PE at a time, as alone (a store would hold every PE's).
TEST(HostInputs, MadeAheadTheyGiveTheReportOfALoneFrame) {
  for (const std::string variant : {"0", "precomposite", "5"}) {
    const auto run = [&](bool ahead) {
      return json::parse(test::run_isolated([&] {
        PlatformSpec spec = PlatformSpec::load(test::source_path("platforms/mp2-4096.xml"));
        RenderRequest req = request("brain64", {30, 20, 0}, variant);
        req.host_threads = 2; // with one, no thread of its own: the work at get()
        HostInputsAhead made(spec, req, {variant}, true);
        Simulation sim(std::move(spec));
        const auto host = made.get();
        if (ahead)
          host->lend_to(req);
        json r = render(sim, req).report;
        r.erase("wall_s");
        r["test_had_plan"] = req.vp_plan != nullptr;
        r["test_had_octrees"] = host->octrees.find(host->volume, frame_layout(sim.spec(), host->volume.dims),
                                                   *find_variant("5").octree, req.scene.threshold) != nullptr;
        return r.dump();
      }));
    };
    json alone = run(false), ahead = run(true);
    EXPECT_EQ(ahead["test_had_plan"], variant != "5") << variant;
    EXPECT_EQ(ahead["test_had_octrees"], false) << variant;
    for (json* r : {&alone, &ahead}) {
      r->erase("test_had_plan");
      r->erase("test_had_octrees");
    }
    EXPECT_EQ(ahead.dump(), alone.dump()) << variant;
  }
}

// A lone frame without the ray caster keeps neither the voxels nor their
// classification once it reads them no more (variant 0: the voxels once
// classified, the classification once its blocks hold it; the octree
// variants: the voxels once the octrees are built, the classification once
// the blocks are made, moved nodes then reading their voxels from their
// owners' blocks), and its report is the one of a frame that keeps both.
// Of a byte volume (box64) only the codes are made. The octree cases move
// nodes with their voxels (static and dynamic balancing) and sample
// exactly (node values, the keep flags from the codes, fetched regions).
TEST(HostInputs, ALoneFrameFreesTheVolumeOnceItReadsItNoMore) {
  struct Case {
    std::string volume, variant;
    bool exact;
  };
  for (const Case& c : {Case{"brain64", "0", false}, Case{"box64", "0", false}, Case{"brain64", "5", false},
                        Case{"brain64", "dynamic", true}, Case{"box64", "dynamic", true},
                        Case{"brain64", "precomposite-5", false}}) {
    const std::string& variant = c.variant;
    const std::string& volume = c.volume;
    const auto run = [&](bool ahead) {
      return json::parse(test::run_isolated([&] {
        PlatformSpec spec = PlatformSpec::load(test::source_path("platforms/mp2-4096.xml"));
        RenderRequest req = request(volume, {30, 20, 0}, variant);
        if (c.exact)
          req.scene.render.node_sampling = NodeSampling::exact;
        req.host_threads = 2;
        HostInputsAhead made(spec, req, {variant}, true);
        Simulation sim(std::move(spec));
        const auto host = made.get();
        const bool codes_only = host->classified.coded() && host->classified.opacity.empty();
        if (ahead)
          host->lend_to_lone_frame(req);
        json r = render(sim, req).report;
        r.erase("wall_s");
        r["test_codes_only"] = codes_only;
        r["test_voxels_kept"] = !host->volume.v.empty();
        r["test_classified_kept"] = !host->classified.opacity.empty() && !host->classified.intensity.empty();
        r["test_any_classified_kept"] = !host->classified.opacity.empty() || !host->classified.intensity.empty() ||
                                        !host->classified.code.empty();
        return r.dump();
      }));
    };
    json alone = run(false), ahead = run(true);
    const std::string what = volume + ", " + variant;
    EXPECT_EQ(ahead["test_voxels_kept"], false) << what;
    EXPECT_EQ(ahead["test_any_classified_kept"], false) << what;
    EXPECT_EQ(alone["test_voxels_kept"], variant != "0") << what; // variant 0's inputs drop the voxels anyway
    EXPECT_EQ(alone["test_classified_kept"], !alone["test_codes_only"].get<bool>()) << what;
    // box64 is of bytes and its value 0 classifies to (0, 0): the blocks
    // read the codes, so the pairs were never made (brain64's values are
    // not all whole numbers: pairs)
    EXPECT_EQ(ahead["test_codes_only"], volume == "box64") << what;
    if (variant != "0") {
      EXPECT_GT(alone["load_balancing"]["nodes_moved"].get<uint64_t>(), 0u) << what;
    }
    for (json* r : {&alone, &ahead}) {
      r->erase("test_codes_only");
      r->erase("test_voxels_kept");
      r->erase("test_classified_kept");
      r->erase("test_any_classified_kept");
    }
    EXPECT_EQ(ahead.dump(), alone.dump()) << what;
  }
}

// A VP plan made for another view is not taken: the frame makes its own.
TEST(HostInputs, APlanMadeForAnotherViewIsNotUsed) {
  const auto run = [](bool other_plan) {
    return json::parse(test::run_isolated([&] {
      Simulation sim(test::source_path("platforms/mp2-4096.xml"));
      RenderRequest req = request("brain64", {30, 20, 0});
      const Volume vol = load_scene_volume(req.scene);
      const VpPlan other = plan_vp_order(frame_layout(sim.spec(), vol.dims), {0, 0, 0}, "coloured", 1);
      if (other_plan)
        req.vp_plan = &other;
      json r = render(sim, req).report;
      r.erase("wall_s");
      return r.dump();
    }));
  };
  EXPECT_EQ(run(true).dump(), run(false).dump());
}

// The report's summary fields are the counts they summarise: the sample
// sends' passes are the sample_send operations' (more than a conflict-free
// schedule's when messages collided), and the fullest PE before balancing
// is the largest of the per-PE counts before it (more than after: variant
// 5 balances box64 from 22 nodes to 1).
TEST(Variant5, ReportSummariesAreTheirCounts) {
  const json rep = report_on_mp2(request("box64", {30, 20, 0}, "5"));
  const json& router = rep["router"];
  const json& sends = rep["operations"]["sample_send"];
  EXPECT_EQ(router["sample_send_passes"], sends["passes"]);
  ASSERT_GT(sends["collisions"].get<uint64_t>(), 0u);
  EXPECT_GT(router["sample_send_passes"].get<uint64_t>(), router["sample_send_conflict_free_passes"].get<uint64_t>());
  EXPECT_EQ(router["sample_sends"], sends["messages"]);
  const auto before = rep["nodes_per_pe"]["before_balancing"].get<std::vector<uint32_t>>();
  const auto after = rep["nodes_per_pe"]["after_balancing"].get<std::vector<uint32_t>>();
  ASSERT_FALSE(before.empty());
  EXPECT_EQ(rep["nodes"]["max_per_pe_before_balancing"].get<uint32_t>(), *std::max_element(before.begin(), before.end()));
  EXPECT_EQ(rep["nodes"]["max_per_pe"].get<uint32_t>(), *std::max_element(after.begin(), after.end()));
  EXPECT_GT(rep["nodes"]["max_per_pe_before_balancing"].get<uint32_t>(), rep["nodes"]["max_per_pe"].get<uint32_t>());
}

TEST(Variant0, ReportSaysWhatItSkipped) {
  const json rep = report_on_mp2(request("box64", {0, 0, 0}));
  std::string stages;
  for (const auto& s : rep["skipped_stages"])
    stages += s["stage"].get<std::string>() + ";";
  EXPECT_NE(stages.find("gradients and shading"), std::string::npos);
  EXPECT_NE(stages.find("linear octree"), std::string::npos);
  for (const char* k : {"platform", "volume", "variant", "view_deg", "threshold", "nodes", "time_s", "router", "xnet",
                        "load_balancing", "precompositing", "image", "wall_s"})
    EXPECT_TRUE(rep.contains(k)) << k;
  EXPECT_EQ(rep["nodes"]["total"], 262144);
  // The default VP order makes every step a permutation of the PEs.
  EXPECT_EQ(rep["schedule"], "coloured");
  EXPECT_EQ(rep["router"]["step_destination_conflicts"], 0);
  EXPECT_EQ(rep["router"]["sample_sends"], 262144);
  EXPECT_NEAR(rep["time_s"]["total"].get<double>(),
              rep["time_s"]["rotation"].get<double>() + rep["time_s"]["compositing"].get<double>(), 1e-12);
}

TEST(Variant0, ShadingRunsOnlyWhenTheSceneAsksAndStillMatches) {
  const json rep = json::parse(test::run_isolated([&] {
    Simulation sim(test::source_path("platforms/mp2-4096.xml"));
    RenderRequest req;
    req.scene = scene_for("ball64");
    req.scene.view_deg = {20, 30, 0};
    req.scene.shading = Shading{0.2, 0.8, {Light{{0, 0, -1}, 1.0}}};
    return render(sim, req).report.dump();
  }));
  for (const auto& s : rep["skipped_stages"])
    EXPECT_NE(s["stage"], "gradients and shading");
  EXPECT_TRUE(rep["operations"].contains("shade"));
  EXPECT_LE(rep["image"]["max_abs_diff_float_vs_reference"].get<double>(), 1e-6);
}

TEST(Precomposite, CountsWhereMIsKnownByHand) {
  const json out = json::parse(test::run_isolated([&] {
    Simulation sim(test::source_path("platforms/mp2-4096.xml"));
    json j;
    for (const auto& view : {Vec3{0, 0, 0}, Vec3{0, 0, 180}, Vec3{30, 20, 0}}) {
      RenderRequest req;
      req.scene.volume_source = "ball64";
      req.scene.view_deg = view;
      req.variant = "precomposite";
      const auto pre = render(sim, req);
      req.variant = "0";
      req.compare_with_raycaster = false;
      const auto base = render(sim, req);
      const auto cmp = compare_images(pre.image, base.image);
      j.push_back({{"pc", pre.report["precompositing"]}, {"max_abs_vs_v0", cmp.max_abs_diff_float},
                   {"max_abs_vs_rc", pre.report["image"]["max_abs_diff_float_vs_reference"]}});
    }
    for (auto& r : j)
      r["pc"].erase("per_pe");
    return j.dump();
  }));
  // Identity view: every VP computes its own point, so each PE has one
  // piece (m = 1) and one segment per column: n^2 = 16 sends instead of
  // n^3 = 64; saved n^3 - m n^2 = 48 per PE, 4096 x 16 sends in all.
  // A 180-degree turn about z maps each block onto one block, z unchanged.
  for (int v = 0; v < 2; ++v) {
    const auto& pc = out[v]["pc"];
    EXPECT_EQ(pc["pieces_max"], 1) << v;
    EXPECT_EQ(pc["sends"], 4096 * 16) << v;
    EXPECT_EQ(pc["sends_without"], 262144) << v;
    EXPECT_EQ(pc["worst_pe_saved"], 48) << v;
    EXPECT_EQ(pc["worst_pe_formula_n3_minus_m_n2"], 48) << v;
  }
  // A general view: more pieces, and the same image as variant 0 (ray
  // segments are composited in ray order: equal up to float rounding).
  EXPECT_GT(out[2]["pc"]["pieces_max"].get<int>(), 1);
  for (const auto& r : out) {
    EXPECT_LE(r["max_abs_vs_v0"].get<double>(), 1e-5);
    EXPECT_LE(r["max_abs_vs_rc"].get<double>(), 1e-6);
  }
}

// A lone variant-0 frame whose colouring outweighs the platform 8 times
// (box512 of bytes on the 4096-PE MP-2: 2.1 GB of lists against about 60
// MB) makes its plan before the platform is loaded; a small one (box64),
// an octree variant (no colouring), a run of frames, and a volume whose
// dims come only once it is read (a scene hook) load it beside the plan.
TEST(HostInputs, ABigColouringIsMadeBeforeThePlatform) {
  const std::string dir = test::temp_dir("plan_first");
  const std::string raw = dir + "/box512.raw";
  test::write_text(raw, "");
  std::filesystem::resize_file(raw, uint64_t{512} * 512 * 512); // sparse: only its size is read
  const PlatformSpec spec = PlatformSpec::load(test::source_path("platforms/mp2-4096.xml"));
  RenderRequest big = request(raw, {30, 20, 0}, "0");
  big.scene.raw.dims = {512, 512, 512};
  big.scene.raw.type = "uint8";
  EXPECT_TRUE(colouring_outweighs_platform(spec, big, true, {}));
  EXPECT_FALSE(colouring_outweighs_platform(spec, big, false, {}));
  EXPECT_FALSE(colouring_outweighs_platform(spec, big, true, [](const Volume&, Scene&) {}));
  RenderRequest octree = big;
  octree.variant = "5";
  EXPECT_FALSE(colouring_outweighs_platform(spec, octree, true, {}));
  EXPECT_FALSE(colouring_outweighs_platform(spec, request("box64", {30, 20, 0}, "0"), true, {}));
}
