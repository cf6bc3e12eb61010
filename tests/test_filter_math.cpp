// The tricubic filter's weights and table shading's normal quantisation
// (model/base/filter.hpp, core/sampling.hpp, core/classify.hpp): pure, no
// machine.
#include <cmath>
#include <numbers>
#include <random>
#include <thread>

#include <bit>

#include <gtest/gtest.h>

#include "classify.hpp"
#include "sampling.hpp"

using namespace pwsim;

namespace {

SamplePoint point_at(double fx, double fy, double fz) {
  SamplePoint sp;
  sp.inside = true;
  sp.base = {10, 10, 10};
  sp.frac = {fx, fy, fz};
  return sp;
}

// 64 taps holding f(x, y, z) at the tap's global coordinates.
template <class F> std::array<Voxel2, 64> taps_of(const SamplePoint& sp, F f) {
  std::array<Voxel2, 64> t{};
  for (int k = 0; k < 64; ++k) {
    const auto q = tap_voxel(sp, Filter::tricubic, k);
    t[k] = {static_cast<float>(f(q[0], q[1], q[2])), 0.5f};
  }
  return t;
}

const double fractions[] = {0.0, 0.25, 0.5, 0.999};

} // namespace

TEST(TricubicFilter, TapsAreTheFourByFourByFourAroundTheCell) {
  EXPECT_EQ(tap_count(Filter::tricubic), 64);
  EXPECT_EQ(tap_offset(Filter::tricubic, 0), (std::array<int, 3>{-1, -1, -1}));
  EXPECT_EQ(tap_offset(Filter::tricubic, 63), (std::array<int, 3>{2, 2, 2}));
  EXPECT_EQ(tap_offset(Filter::tricubic, 1 + 4 * 2 + 16 * 3), (std::array<int, 3>{0, 1, 2}));
  // Trilinear keeps its corner order: corner k at (k & 1, k >> 1 & 1, k >> 2 & 1).
  for (int k = 0; k < 8; ++k)
    EXPECT_EQ(tap_offset(Filter::trilinear, k), (std::array<int, 3>{k & 1, (k >> 1) & 1, (k >> 2) & 1}));
}

// The cubic B-spline's weights sum to 1 and it reproduces linear functions:
// a constant and a ramp come back to float rounding (the result is a
// float32; 1e-5 relative is a few ulps of values near 40). A factor of two,
// a dropped weight or a shifted tap misses by far more.
TEST(TricubicFilter, ReproducesConstantsAndRamps) {
  for (double fx : fractions)
    for (double fy : fractions)
      for (double fz : fractions) {
        const SamplePoint sp = point_at(fx, fy, fz);
        const Voxel2 c = interpolate(sp, taps_of(sp, [](auto, auto, auto) { return 0.7; }), Filter::tricubic);
        EXPECT_NEAR(c.a, 0.7, 1e-6);
        EXPECT_NEAR(c.i, 0.5, 1e-6);
        const auto ramp = [](double x, double y, double z) { return 0.5 * x + 2.0 * y - z + 3; };
        const Voxel2 r = interpolate(sp, taps_of(sp, ramp), Filter::tricubic);
        EXPECT_NEAR(r.a, ramp(10 + fx, 10 + fy, 10 + fz), 1e-5 * 30) << fx << " " << fy << " " << fz;
      }
}

// Non-negative weights: a step from 0 to 1 (the stiffest input) stays in
// [0, 1], where an interpolating cubic such as Catmull-Rom overshoots.
TEST(TricubicFilter, NoOvershootOnAStep) {
  for (double fx : fractions) {
    const SamplePoint sp = point_at(fx, 0.5, 0.5);
    const Voxel2 v = interpolate(sp, taps_of(sp, [](int64_t x, auto, auto) { return x > 10 ? 1.0 : 0.0; }),
                                 Filter::tricubic);
    EXPECT_GE(v.a, 0.0f);
    EXPECT_LE(v.a, 1.0f);
    // Smoothing, not nearest: strictly between the two sides.
    EXPECT_GT(v.a, 0.0f);
    EXPECT_LT(v.a, 1.0f);
  }
}

// Every index decodes to a normal that encodes back to it, for every
// supported table size.
TEST(TableShading, NormalIndexRoundTrips) {
  for (uint32_t bits = 4; bits <= 12; bits += 2) {
    const uint32_t side = 1u << (bits / 2);
    for (uint32_t k = 0; k < side * side; ++k) {
      const Vec3 n = normal_of_index(k, side);
      EXPECT_NEAR(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 1.0, 1e-12);
      EXPECT_EQ(normal_index(n, side), k) << bits << " bits, index " << k;
    }
  }
}

// A normal's quantisation error shrinks with the table: the largest angle
// between 20000 random unit normals and their cell's normal is below 2.5
// cell widths of the octahedral map (its cells span 2/side in u and w, at
// most about 1.1 times that in angle), and halves, within 30 %, from 8 to
// 10 bits. A wrong fold of the lower hemisphere gives errors near pi.
TEST(TableShading, QuantisationErrorShrinksWithTheTable) {
  std::mt19937_64 rng(7); // fixed seed
  std::normal_distribution<double> g(0, 1);
  std::vector<Vec3> normals;
  for (int i = 0; i < 20000; ++i) {
    Vec3 v{g(rng), g(rng), g(rng)};
    const double l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    normals.push_back({v[0] / l, v[1] / l, v[2] / l});
  }
  const auto worst = [&](uint32_t bits) {
    const uint32_t side = 1u << (bits / 2);
    double w = 0;
    for (const Vec3& n : normals) {
      const Vec3 q = normal_of_index(normal_index(n, side), side);
      w = std::max(w, std::acos(std::clamp(n[0] * q[0] + n[1] * q[1] + n[2] * q[2], -1.0, 1.0)));
    }
    return w;
  };
  const double w8 = worst(8), w10 = worst(10);
  EXPECT_LT(w8, 2.5 * 2.0 / 16);
  EXPECT_LT(w10, 2.5 * 2.0 / 32);
  EXPECT_NEAR(w8 / w10, 2.0, 0.6);
}

// Table shading's image is pre-shading's with quantised normals: close to
// it with a large table, further with a small one; a zero gradient gets
// the ambient term in both.
TEST(TableShading, ApproachesPreShadingAsTheTableGrows) {
  Volume v;
  v.dims = {24, 24, 24};
  v.v.resize(24 * 24 * 24);
  for (uint32_t z = 0; z < 24; ++z)
    for (uint32_t y = 0; y < 24; ++y)
      for (uint32_t x = 0; x < 24; ++x) {
        const double r = std::sqrt((x - 11.5) * (x - 11.5) + (y - 11.5) * (y - 11.5) + (z - 11.5) * (z - 11.5));
        v.v[linear_index(v.dims, x, y, z)] = static_cast<float>(std::max(0.0, 255.0 - 20 * r));
      }
  const TransferFunction op{{{0, 0.0}, {255, 0.5}}}, in{{{0, 0.0}, {255, 1.0}}};
  Shading s;
  s.lights = {{{0.3, 0.4, -1}, 1.0}};
  const Classified pre = classify(v, op, in, s);
  const auto max_diff = [&](uint32_t bits) {
    Shading t = s;
    t.mode = "table";
    t.normal_bits = bits;
    const Classified c = classify(v, op, in, t);
    double d = 0;
    for (size_t i = 0; i < c.intensity.size(); ++i)
      d = std::max(d, double(std::fabs(c.intensity[i] - pre.intensity[i])));
    return d;
  };
  const double d4 = max_diff(4), d16 = max_diff(16);
  // diffuse 0.8 times the angle error (about 0.01 rad at 16 bits, 0.6 at 4).
  EXPECT_LT(d16, 0.02);
  EXPECT_GT(d4, 4 * d16);
  // A constant volume has a zero gradient everywhere: the ambient term
  // alone (0.2 x the classified intensity), in both modes.
  Volume flat;
  flat.dims = {4, 4, 4};
  flat.v.assign(64, 200.0f);
  Shading t = s;
  t.mode = "table";
  for (const Shading& m : {s, t}) {
    const Classified c = classify(flat, op, in, m);
    EXPECT_FLOAT_EQ(c.intensity[21], static_cast<float>(static_cast<float>(200.0 / 255) * 0.2)) << m.mode;
  }
}

// Above a million voxels the classification and its shading run in parts
// on a team (the host inputs' thread and the one that joins it): the same
// numbers, bit for bit, and the same byte_valued, as on one thread.
TEST(Classify, ATeamGivesTheOneThreadNumbers) {
  Volume v;
  v.dims = {128, 128, 136}; // 2.2 million voxels: two parts and more
  v.v.resize(v.size());
  for (uint64_t i = 0; i < v.size(); ++i)
    v.v[i] = static_cast<float>((i * 2654435761u) % 256);
  const TransferFunction op{{{0, 0.0}, {255, 0.5}}}, in{{{0, 0.0}, {255, 1.0}}};
  Shading s;
  s.lights = {{{0.3, 0.4, -1}, 1.0}};
  for (const bool whole : {true, false}) {
    if (!whole)
      v.v[v.size() - 3] = 0.5f; // one value not a whole number, in the last part
    const Classified one = classify(v, op, in, s);
    HostTeam team;
    std::jthread joiner([&team] { team.help(); });
    const Classified shared = classify(v, op, in, s, &team);
    team.close();
    EXPECT_EQ(shared.byte_valued, whole);
    EXPECT_EQ(one.byte_valued, whole);
    EXPECT_EQ(shared.opacity, one.opacity);
    EXPECT_EQ(shared.intensity, one.intensity);
  }
}

// An unshaded byte volume's codes stand for its pairs bit for bit; asked
// for codes where they do, classify makes no pairs when a code is (0, 0),
// and the pairs as ever when shaded, not of bytes, or without such a code.
TEST(Classify, CodesStandForThePairsAndReplaceThemWhereTheyDo) {
  Volume v;
  v.dims = {40, 30, 20};
  v.v.resize(v.size());
  for (uint64_t i = 0; i < v.size(); ++i)
    v.v[i] = static_cast<float>((i * 2654435761u) % 256);
  const TransferFunction op{{{0, 0.0}, {90, 0.3}, {255, 0.7}}}, in{{{0, 0.0}, {255, 1.0}}};
  const Classified pairs = classify(v, op, in, std::nullopt);
  ASSERT_TRUE(pairs.coded());
  EXPECT_EQ(pairs.code_of_zero(), 0);
  uint64_t differ = 0;
  for (uint64_t i = 0; i < v.size(); ++i) {
    const uint8_t b = pairs.code[i];
    differ += std::bit_cast<uint32_t>(pairs.code_opacity[b]) != std::bit_cast<uint32_t>(pairs.opacity[i]) ||
              std::bit_cast<uint32_t>(pairs.code_intensity[b]) != std::bit_cast<uint32_t>(pairs.intensity[i]);
  }
  EXPECT_EQ(differ, 0u);
  const Classified codes = classify(v, op, in, std::nullopt, nullptr, ClassifyFor::codes_when_they_do);
  EXPECT_TRUE(codes.opacity.empty() && codes.intensity.empty());
  EXPECT_EQ(codes.code, pairs.code);
  EXPECT_TRUE(codes.byte_valued);
  Shading s;
  s.lights = {{{0.3, 0.4, -1}, 1.0}};
  const Classified shaded = classify(v, op, in, s, nullptr, ClassifyFor::codes_when_they_do);
  EXPECT_FALSE(shaded.coded());
  EXPECT_EQ(shaded.opacity.size(), v.size());
  const Classified no_zero =
      classify(v, TransferFunction{{{0, 0.1}, {255, 0.7}}}, in, std::nullopt, nullptr, ClassifyFor::codes_when_they_do);
  EXPECT_EQ(no_zero.code_of_zero(), -1);
  EXPECT_EQ(no_zero.opacity.size(), v.size());
  v.v[7] = 0.5f;
  const Classified not_bytes = classify(v, op, in, std::nullopt, nullptr, ClassifyFor::codes_when_they_do);
  EXPECT_FALSE(not_bytes.coded());
  EXPECT_EQ(not_bytes.opacity.size(), v.size());
}
