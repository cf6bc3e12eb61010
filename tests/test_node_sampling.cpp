// Node sampling (docs/algorithms.md): a node of one
// voxel is sampled where variant 0 samples that voxel, at the
// reconstruction point of its own destination, so variant 1 (every voxel a
// node of its own, nothing removed, no balancing) renders variant 0's float
// image bit for bit, on the SIMD and the MIMD machine models.
#include <algorithm>
#include <cmath>
#include <cstdlib>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "harness.hpp"
#include "render.hpp"

using namespace pwsim;
using nlohmann::json;

namespace {

// The views of the stability suite (tests/test_stability.cpp: at and 1e-9
// from 90 and 180 degrees, 45-degree diagonals, two oblique views) and the
// tables' views.
const std::vector<Vec3> stability_views{{0, 0, 0},        {45, 0, 0},   {0, 90, 0},  {0, 90 + 1e-9, 0},
                                        {0, 180 - 1e-9, 0}, {45, 45, 0}, {30, 20, 10}, {30, 20, 0},
                                        {45, 30, 15},     {10, 60, 5}};

// The quick suite's subset for the slower cases (every view with
// PWSIM_LONG=1, the long label's PaperScaleNodeSampling): axis-aligned, a
// view 1e-9 from 90 degrees, an oblique one.
std::vector<Vec3> views_for(size_t quick_count) {
  if (std::getenv("PWSIM_LONG") || quick_count >= stability_views.size())
    return stability_views;
  const std::vector<Vec3> some{{0, 0, 0}, {0, 90 + 1e-9, 0}, {30, 20, 10}};
  return {some.begin(), some.begin() + static_cast<long>(std::min(quick_count, some.size()))};
}

// Largest |difference| of C and of A between variants 1 and 0, per view.
json variant1_vs_variant0(const std::string& platform, const std::string& volume, const std::vector<Vec3>& views) {
  return json::parse(test::run_isolated([=] {
    Simulation sim(test::source_path("platforms/" + platform + ".xml"));
    json out = json::array();
    for (const Vec3& view : views) {
      RenderRequest req;
      req.scene.volume_source = volume;
      req.scene.view_deg = view;
      req.compare_with_raycaster = false;
      req.variant = "0";
      const Image a = render(sim, req).image;
      req.variant = "1";
      const Image b = render(sim, req).image;
      double dc = 0, da = 0, sum = 0;
      for (uint32_t y = 0; y < a.height(); ++y)
        for (uint32_t x = 0; x < a.width(); ++x) {
          dc = std::max(dc, double(std::fabs(a.c(x, y) - b.c(x, y))));
          da = std::max(da, double(std::fabs(a.a(x, y) - b.a(x, y))));
          sum += a.c(x, y);
        }
      out.push_back({{"view", view}, {"max_abs_c", dc}, {"max_abs_a", da}, {"sum_c", sum}});
    }
    return out.dump();
  }));
}

void expect_bit_for_bit(const std::string& platform, const std::string& volume, size_t quick_views = 99) {
  const std::vector<Vec3> views = views_for(quick_views);
  const json rows = variant1_vs_variant0(platform, volume, views);
  ASSERT_EQ(rows.size(), views.size());
  for (const auto& r : rows) {
    // Exact: both variants take the same sample from the same voxels and
    // send it to the same point; tolerance 0.
    EXPECT_EQ(r["max_abs_c"].get<double>(), 0.0) << platform << " " << volume << " " << r["view"];
    EXPECT_EQ(r["max_abs_a"].get<double>(), 0.0) << platform << " " << volume << " " << r["view"];
    // Guard against a pass on two empty images.
    EXPECT_GT(r["sum_c"].get<double>(), 1.0) << platform << " " << volume << " " << r["view"];
  }
}

} // namespace

TEST(NodeSampling, Variant1IsVariant0BitForBitSimdBox64) { expect_bit_for_bit("mp2-4096", "box64"); }
TEST(NodeSampling, Variant1IsVariant0BitForBitSimdBrain64) { expect_bit_for_bit("mp2-4096", "brain64"); }
TEST(NodeSampling, Variant1IsVariant0BitForBitSimdBrainsmall64) { expect_bit_for_bit("mp2-4096", "brainsmall64", 3); }
// Values finer than 8 bits: the samples come from the classified float
// field in both variants (the octree's 1-byte values only shape the
// nodes), so the bound is 0 here too.
TEST(NodeSampling, Variant1IsVariant0BitForBitSimdBall64) { expect_bit_for_bit("mp2-4096", "ball64", 3); }
TEST(NodeSampling, Variant1IsVariant0BitForBitSimdMarschnerLobb64) { expect_bit_for_bit("mp2-4096", "ml64", 3); }
TEST(NodeSampling, Variant1IsVariant0BitForBitMimdTorusBrain64) { expect_bit_for_bit("t3d-256", "brain64", 3); }
TEST(NodeSampling, Variant1IsVariant0BitForBitMimdFatTreeBox64) { expect_bit_for_bit("cs2-256", "box64", 1); }
