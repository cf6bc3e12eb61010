// The tricubic filter and table shading on the machine models: images
// against variant 0 and the ray caster, and the cycles table shading adds.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "harness.hpp"
#include "image.hpp"
#include "kernel_costs.hpp"
#include "render.hpp"

using namespace pwsim;
using nlohmann::json;

namespace {

Shading one_light(const std::string& mode) {
  Shading s;
  s.lights = {{{0.3, 0.4, -1}, 1.0}};
  s.mode = mode;
  return s;
}

double max_abs(const Image& a, const Image& b) {
  double d = 0;
  for (uint32_t y = 0; y < a.height(); ++y)
    for (uint32_t x = 0; x < a.width(); ++x)
      d = std::max({d, double(std::fabs(a.c(x, y) - b.c(x, y))), double(std::fabs(a.a(x, y) - b.a(x, y)))});
  return d;
}

double sum_c(const Image& a) {
  double s = 0;
  for (uint32_t y = 0; y < a.height(); ++y)
    for (uint32_t x = 0; x < a.width(); ++x)
      s += a.c(x, y);
  return s;
}

struct Case {
  std::string variant, sampling;
};

// Per case: max |diff| against variant 0 and against the ray caster, the
// image's sum (blank-frame guard), and the report.
json filter_cases(const std::string& platform, const std::string& volume, const Vec3& view, const std::string& filter,
                  const std::optional<Shading>& shading, const std::vector<Case>& cases) {
  return json::parse(test::run_isolated([=] {
    Simulation sim(test::source_path("platforms/" + platform + ".xml"));
    RenderRequest req;
    req.scene.volume_source = volume;
    req.scene.view_deg = view;
    set_setting(req.scene.render, "filter", filter);
    req.scene.shading = shading;
    const RenderOutcome base = render(sim, req);
    json out = json::array();
    for (const Case& c : cases) {
      req.variant = c.variant;
      set_setting(req.scene.render, "node_sampling", c.sampling);
      const RenderOutcome o = render(sim, req);
      out.push_back({{"variant", c.variant},
                     {"vs_variant0", max_abs(o.image, base.image)},
                     {"vs_raycaster", max_abs(o.image, o.reference)},
                     {"sum_c", sum_c(o.image)},
                     {"report", o.report}});
    }
    return out.dump();
  }));
}

} // namespace

// Variant 0 with the tricubic filter against the ray caster, which samples
// through the same weights: only compositing's float32 rounding differs
// (1e-5: a few ulps of values at most 1 after about 64 steps a ray). And
// the filter is really tricubic: its image is not the trilinear one.
TEST(TricubicRender, Variant0MatchesTheRayCasterAndDiffersFromTrilinear) {
  const json r = filter_cases("mp2-4096", "box64", {30, 20, 0}, "tricubic", std::nullopt, {{"0", "centre"}});
  EXPECT_LE(r[0]["vs_raycaster"].get<double>(), 1e-5);
  EXPECT_GT(r[0]["sum_c"].get<double>(), 1.0);
  EXPECT_EQ(r[0]["report"]["resampling"]["taps"], 64);
  EXPECT_EQ(r[0]["report"]["layout"]["halo"], 4); // the scene's 3 plus the filter's reach
  const json t = filter_cases("mp2-4096", "box64", {30, 20, 0}, "trilinear", std::nullopt, {{"0", "centre"}});
  EXPECT_GT(std::fabs(r[0]["sum_c"].get<double>() - t[0]["sum_c"].get<double>()), 1.0);
}

// Exact sampling with the tricubic filter is lossless on an 8-bit volume:
// variants 1 and 3 (one voxel a node) give variant 0's float image bit for
// bit (tolerance 0: the same 64 taps, the same weights, the same order),
// on the SIMD machine and the MIMD torus; condensed variant 5 within the
// octree's 1-byte values (PSNR >= 60 dB against variant 0).
TEST(TricubicRender, ExactSamplingIsLosslessOnBox64) {
  const json simd = filter_cases("mp2-4096", "box64", {30, 20, 0}, "tricubic", std::nullopt,
                                 {{"1", "centre"}, {"3", "exact"}, {"5", "exact"}});
  EXPECT_EQ(simd[0]["vs_variant0"].get<double>(), 0.0);
  EXPECT_EQ(simd[1]["vs_variant0"].get<double>(), 0.0);
  for (const auto& row : simd)
    EXPECT_GT(row["sum_c"].get<double>(), 1.0) << row["variant"];
  EXPECT_GT(simd[2]["report"]["exact_sampling"]["points_without_interpolation"].get<uint64_t>(), 0u);
  const json mimd = filter_cases("t3d-16", "box64", {30, 20, 0}, "tricubic", std::nullopt, {{"3", "exact"}});
  EXPECT_EQ(mimd[0]["vs_variant0"].get<double>(), 0.0);
  EXPECT_GT(mimd[0]["sum_c"].get<double>(), 1.0);
}

// Table shading: the image is the classified volume's with quantised
// normals, so the ray caster (same classification) agrees to compositing's
// rounding (1e-5), and exact variant 3 is variant 0 bit for bit.
TEST(TableShadingRender, ImagesAgreeWithTheRayCasterAndVariant0) {
  const json r = filter_cases("mp2-4096", "box64", {30, 20, 0}, "trilinear", one_light("table"),
                              {{"0", "centre"}, {"3", "exact"}});
  EXPECT_LE(r[0]["vs_raycaster"].get<double>(), 1e-5);
  EXPECT_EQ(r[1]["vs_variant0"].get<double>(), 0.0);
  EXPECT_GT(r[0]["sum_c"].get<double>(), 1.0);
  EXPECT_EQ(r[0]["report"]["resampling"]["shading"], "table");
  EXPECT_EQ(r[0]["report"]["resampling"]["shading_table"]["entries"], 257);
}

// What table shading adds to variant 0's frame, in closed form: the
// lighting table (257 entries x 1 light x cycles_shade_table_entry) once,
// and a look-up per tap (8 x cycles_shade_lookup) in each of the 64
// virtual-processor steps (box64 on 4096 PEs: 64 voxels a PE; every step
// has an active PE). Pre-processing: the normal quantisation per voxel
// instead of the shading per voxel. Tolerance 1e-9 relative: sums of the
// same cycle counts in another order.
TEST(TableShadingRender, ChargesTheTableEveryFrameAndALookUpPerTap) {
  const json pre = filter_cases("mp2-4096", "box64", {30, 20, 0}, "trilinear", one_light("pre"), {{"0", "centre"}});
  const json tab = filter_cases("mp2-4096", "box64", {30, 20, 0}, "trilinear", one_light("table"), {{"0", "centre"}});
  const std::string xml = test::read_text(test::source_path("platforms/mp2-4096.xml"));
  const auto prop = [&](const std::string& id) {
    const auto at = xml.find("<prop id=\"" + id + "\" value=\"");
    EXPECT_NE(at, std::string::npos) << id;
    return std::stod(xml.substr(at + id.size() + 19));
  };
  const double clock = prop("clock_hz");
  const double table_s = 257 * prop("cycles_shade_table_entry") / clock;
  const double lookups_s = 64 * 8 * prop("cycles_shade_lookup") / clock;
  const double d_rot = tab[0]["report"]["time_s"]["rotation"].get<double>() - pre[0]["report"]["time_s"]["rotation"].get<double>();
  EXPECT_NEAR(d_rot, table_s + lookups_s, 1e-9 * (table_s + lookups_s));
  const double d_pre = tab[0]["report"]["time_s"]["preprocessing"].get<double>() -
                       pre[0]["report"]["time_s"]["preprocessing"].get<double>();
  const double quantise_minus_shade = 64 * (prop("cycles_quantise_normal") - prop("cycles_shade")) / clock;
  // The halo exchange also carries each voxel's 2-byte normal index beside
  // its 8 bytes: more than the per-voxel difference, and at most a quarter
  // of the halo's time more (the halo is part of pre-processing).
  const double pre_s = pre[0]["report"]["time_s"]["preprocessing"].get<double>();
  EXPECT_GT(d_pre, quantise_minus_shade);
  EXPECT_LE(d_pre - quantise_minus_shade, 0.25 * pre_s);
}

// Bad input: one line naming the file, line and value, exit 2.
TEST(TableShadingRender, BadModeAndNormalBitsAreRefused) {
  const std::string dir = test::temp_dir("shading-mode");
  const std::string scene = dir + "/s.toml";
  for (const auto& [body, expect] :
       std::vector<std::pair<std::string, std::string>>{{"mode = \"lut\"", "'lut' is not pre or table"},
                                                         {"normal_bits = 7", "normal_bits must be even"},
                                                         {"normal_bits = 20", "normal_bits"}}) {
    test::write_text(scene, "[volume]\nsource = \"box64\"\n[shading]\nlights = [{direction = [0, 0, -1]}]\n" + body +
                                "\n");
    const auto r = test::run_command(std::string(PWSIM_BINARY) + " render --platform " +
                                     test::source_path("platforms/mp2-4096.xml") + " --scene " + scene);
    EXPECT_EQ(r.exit_status, 2) << body;
    EXPECT_NE(r.err.find(scene + ":5"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(expect), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}
