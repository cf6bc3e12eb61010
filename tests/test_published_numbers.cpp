// Closed forms for numbers a run report publishes that no other test pins
// (issue 31): each halo exchange's messages, bytes, passes and simulated
// time, the pre-processing time they add up to, the shading cycles per
// light, the exact-sampling charges, and the pre-compositing counts on a
// machine whose sub-volumes are not cubes. Every expected value is
// computed here from the platform file's own properties (PlatformSpec),
// the hop and pass formula of tests/test_machine.cpp and the halo's slab
// geometry, never read back from the program.
#include <cmath>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "harness.hpp"
#include "platform_spec.hpp"
#include "render.hpp"

using namespace pwsim;
using nlohmann::json;

namespace {

// Simulated times are sums of a few hundred event dates in doubles: 1e-9
// relative is far above their rounding and far below one cycle of any
// operation (a cycle is 80 ns of a halo phase of at least 5 us).
constexpr double rel_tol = 1e-9;

struct Platform {
  PlatformSpec spec;
  double clock_hz;
  double hop_s(double bytes) const { return 2 * spec.xnet().lat_s + bytes / spec.xnet().bw_Bps; }
  double pass_s(double bytes) const { return 2 * spec.router().lat_s + bytes / spec.router().bw_Bps; }
  uint64_t pes_per_cluster() const {
    return uint64_t(spec.integer("router_cluster_rows") * spec.integer("router_cluster_cols"));
  }
  // A kernel cost as the frame charges it: the property rounded to whole
  // cycles (KernelCosts::from), in seconds.
  double cycles_s(const std::string& name, double times = 1) const {
    return double(std::llround(spec.real("cycles_" + name))) * times / clock_hz;
  }
};

Platform platform(const std::string& name) {
  Platform p{PlatformSpec::load(test::source_path("platforms/" + name + ".xml")), 0};
  p.clock_hz = p.spec.real("clock_hz");
  return p;
}

// Renders each request on `platform` in one child; the reports, and the
// layout's sub-volume and blocks (to say which machine the case is on).
json reports(const std::string& platform, const std::vector<RenderRequest>& reqs) {
  return json::parse(test::run_isolated([=] {
    Simulation sim(test::source_path("platforms/" + platform + ".xml"));
    json out = json::array();
    for (const RenderRequest& r : reqs)
      out.push_back(render(sim, r).report);
    return out.dump();
  }));
}

RenderRequest frame(const std::string& volume, const std::string& variant, const Vec3& view = {30, 20, 0}) {
  RenderRequest r;
  r.scene.volume_source = volume;
  r.scene.view_deg = view;
  r.variant = variant;
  r.compare_with_raycaster = false;
  return r;
}

void expect_rel(double got, double want, const std::string& what) {
  EXPECT_NEAR(got, want, rel_tol * std::fabs(want)) << what;
}

// An operation's time summed over `steps` plural steps, each the
// difference of two clock dates late in a frame (up to about 1 s): each
// step's difference carries about 1e-16 s of rounding, so 1e-12 s a step
// (far below a cycle, 80 ns) is allowed beside the relative tolerance.
void expect_steps(double got, double want, double steps, const std::string& what) {
  EXPECT_NEAR(got, want, rel_tol * std::fabs(want) + 1e-12 * steps) << what;
}

// The halo exchange of a 64^3 frame, phase by phase, in closed form:
//  - h = min(scene halo 3 + the filter's reach (tricubic 1), the smallest
//    sub-volume side);
//  - the slab of phase x is h * sy * sz voxels, of y (sx + 2h) * h * sz
//    (it carries the x halo), of z (sx + 2h) * (sy + 2h) * h;
//  - every block with a neighbour on that side sends one message of
//    slab * 8 bytes (two float32 a voxel): (B_axis - 1) * (the other
//    blocks) messages;
//  - x and y are one X-net hop: hop_s(bytes); z crosses the router between
//    z-layers tiled on the PE grid, whole clusters to whole clusters, so
//    the pass count is the PEs of a cluster and each pass costs
//    pass_s(bytes), no collision.
// Pre-processing is the classification (cycles_classify a voxel) and the
// six phases, nothing else (no shading).
void check_halo(const std::string& plat, const std::array<int64_t, 3>& sub, const std::array<int64_t, 3>& want_h) {
  const Platform P = platform(plat);
  const std::array<std::string, 3> filters{"nearest", "trilinear", "tricubic"};
  std::vector<RenderRequest> reqs;
  for (const std::string& f : filters) {
    reqs.push_back(frame("box64", "0"));
    set_setting(reqs.back().scene.render, "filter", f);
  }
  const json reps = reports(plat, reqs);
  const std::array<int64_t, 3> blocks{64 / sub[0], 64 / sub[1], 64 / sub[2]};
  const uint64_t voxels = uint64_t(sub[0] * sub[1] * sub[2]);
  for (size_t f = 0; f < reps.size(); ++f) {
    const json& ops = reps[f]["operations"];
    const int64_t h = want_h[f];
    const std::string what = plat + " " + filters[f] + " halo " + std::to_string(h);
    double halo_s = 0;
    for (int axis = 0; axis < 3; ++axis) {
      const int64_t slab = axis == 0   ? h * sub[1] * sub[2]
                           : axis == 1 ? (sub[0] + 2 * h) * h * sub[2]
                                       : (sub[0] + 2 * h) * (sub[1] + 2 * h) * h;
      const uint64_t bytes = uint64_t(slab) * 8;
      const uint64_t msgs = uint64_t((blocks[axis] - 1) * blocks[(axis + 1) % 3] * blocks[(axis + 2) % 3]);
      for (const char* sign : {"+", "-"}) {
        const std::string label = std::string("halo_") + "xyz"[axis] + sign;
        ASSERT_TRUE(ops.contains(label)) << what << ": " << label;
        const json& c = ops[label];
        EXPECT_EQ(c["ops"].get<uint64_t>(), 1u) << what << " " << label;
        EXPECT_EQ(c["messages"].get<uint64_t>(), msgs) << what << " " << label;
        EXPECT_EQ(c["bytes"].get<uint64_t>(), msgs * bytes) << what << " " << label;
        EXPECT_EQ(c["collisions"].get<uint64_t>(), 0u) << what << " " << label;
        const uint64_t passes = axis < 2 ? 1 : P.pes_per_cluster();
        EXPECT_EQ(c["passes"].get<uint64_t>(), passes) << what << " " << label;
        const double t = axis < 2 ? P.hop_s(double(bytes)) : double(passes) * P.pass_s(double(bytes));
        expect_rel(c["simulated_s"].get<double>(), t, what + " " + label);
        halo_s += t;
      }
    }
    const double classify_s = P.cycles_s("classify", double(voxels));
    expect_rel(ops["classify"]["simulated_s"].get<double>(), classify_s, what + " classify");
    expect_rel(reps[f]["time_s"]["preprocessing"].get<double>(), classify_s + halo_s, what + " preprocessing");
  }
}

} // namespace

// The 4096-PE MP-2: 4 x 4 x 4 sub-volumes (cubes); the tricubic halo is 4.
TEST(HaloClosedForm, CubicSubVolumesOnTheMp2_4096) { check_halo("mp2-4096", {4, 4, 4}, {3, 3, 4}); }

// The 1024-PE MP-1: 64^3 in 8 x 16 x 8 blocks of 8 x 4 x 8 voxels (not
// cubes: the x, y and z slabs all differ).
TEST(HaloClosedForm, NonCubicSubVolumesOnTheMp1_1024) { check_halo("mp1-1024", {8, 4, 8}, {3, 3, 4}); }

// The 16384-PE MP-2: 2 x 2 x 4 sub-volumes; every filter's halo is capped
// at the smallest side, 2.
TEST(HaloClosedForm, ThinSubVolumesOnTheMp2_16384) { check_halo("mp2-16384", {2, 2, 4}, {2, 2, 2}); }

// Shading's cycles grow with the lights: pre-shading charges cycles_shade
// per voxel and light, table shading cycles_shade_table_entry per entry and
// light (the table of 2^8 + 1 = 257 entries by default). Three lights, so
// a charge for one light (or for the first only) fails. box64 on the
// 4096-PE MP-2: 64 voxels a PE.
TEST(ShadingClosedForm, CyclesPerLightForThreeLights) {
  const Platform P = platform("mp2-4096");
  Shading s;
  s.lights = {{{0.3, 0.4, -1}, 1.0}, {{0, 0, -1}, 0.5}, {{-1, 0.2, -0.5}, 0.25}};
  RenderRequest pre = frame("box64", "0");
  pre.scene.shading = s;
  RenderRequest tab = pre;
  tab.scene.shading->mode = "table";
  const json r = reports("mp2-4096", {pre, tab});
  expect_rel(r[0]["operations"]["shade"]["simulated_s"].get<double>(), P.cycles_s("shade", 64 * 3), "shade");
  EXPECT_FALSE(r[0]["operations"].contains("shading_table"));
  ASSERT_EQ(r[1]["resampling"]["shading_table"]["entries"], 257);
  expect_rel(r[1]["operations"]["shading_table"]["simulated_s"].get<double>(),
             P.cycles_s("shade_table_entry", 257 * 3), "shading_table");
  expect_rel(r[1]["operations"]["quantise_normal"]["simulated_s"].get<double>(), P.cycles_s("quantise_normal", 64),
             "quantise_normal");
  EXPECT_FALSE(r[1]["operations"].contains("shade"));
  // Table shading's halo carries each voxel's 2-byte normal index beside
  // its 8 bytes: every phase's bytes are 10/8 of pre-shading's.
  for (const char* label : {"halo_x+", "halo_x-", "halo_y+", "halo_y-", "halo_z+", "halo_z-"})
    EXPECT_EQ(r[1]["operations"][label]["bytes"].get<uint64_t>() * 8,
              r[0]["operations"][label]["bytes"].get<uint64_t>() * 10)
        << label;
}

namespace {

// Exact sampling's charges in closed form: every point transform is
// cycles_transform, every interpolated point one sample of the frame's
// filter (cycles_trilinear_sample), every point inside its node one memory
// word; one plural step each, so an operation's time is its steps times
// the cycles. And the counts add up: a point is either inside its node,
// interpolated or outside the volume.
void check_exact_charges(const json& rep, const Platform& P, const std::string& what) {
  const json& ops = rep["operations"];
  const json& ex = rep["exact_sampling"];
  ASSERT_TRUE(ops.contains("resample")) << what;
  for (const auto& [label, cost] : {std::pair<std::string, std::string>{"resample", "trilinear_sample"},
                                    {"exact_point", "transform"}, {"node_value", "memory_word"}}) {
    ASSERT_TRUE(ops.contains(label)) << what << ": " << label;
    const double steps = ops[label]["ops"].get<double>();
    expect_steps(ops[label]["simulated_s"].get<double>(), P.cycles_s(cost, steps), steps, what + " " + label);
  }
  EXPECT_LE(ex["points_fetching"].get<uint64_t>(), ex["points_interpolated"].get<uint64_t>()) << what;
  EXPECT_EQ(ex["voxels_fetched"], rep["router"]["neighbour_fetches"]) << what;
}

} // namespace

// Exact sampling pinned on box64 and brain64 (threshold 97, as the
// tables' brain64 rows): the counts of points inside a node, interpolated,
// fetching, and the voxels fetched. These are counts of a deterministic
// frame (tolerance 0); they move only when which points read only their
// node's voxels changes (the inside-a-node rule, tests/test_exact_inside.cpp)
// or the layout or assignment changes: then regenerate them on purpose.
TEST(ExactSamplingCounts, PinnedOnBox64AndBrain64) {
  const Platform P = platform("mp2-4096");
  std::vector<RenderRequest> reqs;
  for (const std::string vol : {"box64", "brain64"})
    for (const std::string v : {"2", "5"}) {
      reqs.push_back(frame(vol, v));
      reqs.back().scene.render.node_sampling = NodeSampling::exact;
      if (vol == "brain64")
        reqs.back().scene.threshold = 97;
    }
  const json r = reports("mp2-4096", reqs);
  // {points_without_interpolation, points_interpolated, points_fetching, voxels_fetched}
  const std::vector<std::array<uint64_t, 4>> want{
      {3267, 29490, 443, 3544}, {9587, 23170, 272, 2176}, {11, 117862, 2084, 16668}, {11, 117862, 2084, 16668}};
  const char* names[] = {"box64 2", "box64 5", "brain64 2", "brain64 5"};
  for (size_t i = 0; i < r.size(); ++i) {
    const json& ex = r[i]["exact_sampling"];
    const std::array<uint64_t, 4> got{ex["points_without_interpolation"].get<uint64_t>(),
                                      ex["points_interpolated"].get<uint64_t>(),
                                      ex["points_fetching"].get<uint64_t>(), ex["voxels_fetched"].get<uint64_t>()};
    EXPECT_EQ(got, want[i]) << names[i] << ": " << ex.dump();
    check_exact_charges(r[i], P, names[i]);
  }
}

// Pre-compositing on the 16384-PE MP-2, whose 64^3 sub-volumes are
// 2 x 2 x 4 (n^2, the columns of a sub-volume, is sx * sy = 4, not 16 nor
// 8): at the identity view and a half turn about z every PE's 16 samples
// go to one PE (m = 1) in one segment a column, 4 sends, saving
// 16 - 1 * 4 = 12. At a general view the formula n^3 - m n^2 is the worst
// PE's sends without pre-compositing less its pieces times sx * sy, and
// the saving is what it sends less.
TEST(PrecompositeNonCubic, CountsAndFormulaOnTheMp2_16384) {
  const json r = reports("mp2-16384", {frame("ball64", "precomposite", {0, 0, 0}),
                                       frame("ball64", "precomposite", {0, 0, 180}),
                                       frame("ball64", "precomposite", {30, 20, 0})});
  for (int v = 0; v < 2; ++v) {
    const json& pc = r[v]["precompositing"];
    EXPECT_EQ(pc["pieces_max"], 1) << v;
    EXPECT_EQ(pc["sends"], 16384 * 4) << v;
    EXPECT_EQ(pc["sends_without"], 262144) << v;
    EXPECT_EQ(pc["worst_pe_saved"], 12) << v;
    EXPECT_EQ(pc["worst_pe_formula_n3_minus_m_n2"], 12) << v;
  }
  const json& pc = r[2]["precompositing"];
  const size_t w = pc["worst_pe"].get<size_t>();
  const int64_t without = pc["per_pe"]["sends_without"][w].get<int64_t>();
  const int64_t sends = pc["per_pe"]["sends"][w].get<int64_t>();
  const int64_t m = pc["per_pe"]["pieces"][w].get<int64_t>();
  EXPECT_EQ(m, pc["pieces_max"].get<int64_t>());
  EXPECT_GT(m, 1);
  EXPECT_EQ(pc["worst_pe_formula_n3_minus_m_n2"].get<int64_t>(), without - m * 2 * 2);
  EXPECT_EQ(pc["worst_pe_saved"].get<int64_t>(), without - sends);
}
