// Shear-warp (algorithms/core/shear_warp.hpp): the factorisation against
// closed forms and against the definition p = R^T (s - c) + c, the image
// at axis views against the ray caster (bit for bit), run-length skipping
// (bit for bit) and early termination (within its bound), and agreement
// with VolPack through volpack_render.
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "classify.hpp"
#include "raycast.hpp"
#include "shear_warp.hpp"
#include "volume_io.hpp"

namespace pwsim {
namespace {

constexpr double pi = 3.14159265358979323846;

Classified classified(const std::string& volume, double max_opacity = 0.1) {
  const Volume v = make_builtin_volume(volume);
  return classify(v, TransferFunction{{{0, 0.0}, {255, max_opacity}}}, TransferFunction{{{0, 0.0}, {255, 1.0}}},
                  std::nullopt);
}

TEST(ShearWarpFactors, AxisViewIsTheIdentity) {
  const Dims d{64, 48, 32};
  const ShearWarpFactors f = shear_warp_factors(d, {0, 0, 0});
  EXPECT_EQ(f.principal, 2);
  EXPECT_EQ(f.axis_i, 0);
  EXPECT_EQ(f.axis_j, 1);
  EXPECT_TRUE(f.ascending);
  EXPECT_EQ(f.shear[0], 0.0);
  EXPECT_EQ(f.shear[1], 0.0);
  EXPECT_EQ(f.offset[0], 0.0);
  EXPECT_EQ(f.offset[1], 0.0);
  EXPECT_EQ(f.step, 1.0);
  EXPECT_EQ(f.slices, 32u);
  EXPECT_EQ(f.width, 65u);
  EXPECT_EQ(f.height, 49u);
  const std::array<std::array<double, 3>, 2> id{{{1, 0, 0}, {0, 1, 0}}};
  EXPECT_EQ(f.warp, id);
}

// A quarter turn about x looks along object +y (R^T e_z = (0, 1, 0)): y is
// the principal axis, the intermediate image's axes are z and x.
TEST(ShearWarpFactors, QuarterTurnAboutXLooksAlongY) {
  const Dims d{64, 64, 64};
  const ShearWarpFactors f = shear_warp_factors(d, {90, 0, 0});
  EXPECT_EQ(f.principal, 1);
  EXPECT_EQ(f.axis_i, 2);
  EXPECT_EQ(f.axis_j, 0);
  EXPECT_TRUE(f.ascending);
  EXPECT_EQ(f.shear[0], 0.0);
  EXPECT_EQ(f.shear[1], 0.0);
  EXPECT_EQ(f.step, 1.0);
  const ShearWarpFactors b = shear_warp_factors(d, {-90, 0, 0});
  EXPECT_EQ(b.principal, 1);
  EXPECT_FALSE(b.ascending);
}

// A turn by a about y: d = (-sin a, 0, cos a), so z is principal, the
// shear is (-tan a, 0), a ray steps 1 / cos a between slices, and the warp
// is u = (x - cx) / cos a + cx + cz tan a, v = y (closed form: the ray
// through (x, y) meets slice 0 at p0_x + tan a p0_z).
TEST(ShearWarpFactors, TurnAboutYClosedForm) {
  const Dims d{64, 64, 64};
  for (const double deg : {20.0, -35.0, 44.0}) {
    const double a = deg * pi / 180, t = std::tan(a);
    const ShearWarpFactors f = shear_warp_factors(d, {0, deg, 0});
    const double cx = 31.5, cz = 31.5;
    const double off = std::floor(std::min(0.0, t * 63));
    EXPECT_EQ(f.principal, 2) << deg;
    EXPECT_TRUE(f.ascending) << deg;
    EXPECT_NEAR(f.shear[0], -t, 1e-12) << deg;
    EXPECT_NEAR(f.shear[1], 0.0, 1e-12) << deg;
    EXPECT_NEAR(f.step, 1 / std::cos(a), 1e-12) << deg;
    EXPECT_EQ(f.offset[0], off) << deg;
    EXPECT_EQ(f.width, 64u + 1 + static_cast<uint32_t>(std::ceil(std::fabs(t) * 63))) << deg;
    EXPECT_NEAR(f.warp[0][0], 1 / std::cos(a), 1e-12) << deg;
    EXPECT_NEAR(f.warp[0][1], 0.0, 1e-12) << deg;
    EXPECT_NEAR(f.warp[0][2], cx + cz * t - cx / std::cos(a) - off, 1e-9) << deg;
    EXPECT_NEAR(f.warp[1][0], 0.0, 1e-12) << deg;
    EXPECT_NEAR(f.warp[1][1], 1.0, 1e-12) << deg;
    EXPECT_NEAR(f.warp[1][2], 0.0, 1e-9) << deg;
  }
}

// Oblique views against the definition: the point of slice n on the ray
// of screen pixel (x, y), from the factors (shear, offset, warp, depth), is
// the backward map of (x, y, z) at the depth the factors give; the
// principal axis has the largest |d|; every slice's footprint fits the
// intermediate image. Tolerance 1e-9 voxels: double rounding of a few
// dozen operations on numbers below 200.
TEST(ShearWarpFactors, ObliqueViewsMatchTheBackwardMap) {
  const Dims d{64, 48, 40};
  for (const Vec3 view : {Vec3{30, 20, 0}, Vec3{45, 30, 15}, Vec3{10, 60, 5}, Vec3{-120, 33, 71}, Vec3{170, -80, 5}}) {
    const ShearWarpFactors f = shear_warp_factors(d, view);
    const Mat3 r = rotation_matrix(view);
    const Vec3 c = volume_centre(d);
    for (int m = 0; m < 3; ++m)
      EXPECT_GE(std::fabs(r[2][f.principal]), std::fabs(r[2][m]));
    EXPECT_EQ(f.ascending, r[2][f.principal] > 0);
    for (const auto& [x, y] : {std::pair{0.0, 0.0}, {63.0, 47.0}, {17.25, 30.5}, {40.0, 3.0}})
      for (const uint32_t n : {0u, 7u, d[f.principal] - 1}) {
        const double u = f.warp[0][0] * x + f.warp[0][1] * y + f.warp[0][2];
        const double v = f.warp[1][0] * x + f.warp[1][1] * y + f.warp[1][2];
        Vec3 p{};
        p[f.principal] = n;
        p[f.axis_i] = u + f.offset[0] + f.shear[0] * n;
        p[f.axis_j] = v + f.offset[1] + f.shear[1] * n;
        const double z = f.depth[0] * u + f.depth[1] * v + f.depth[2] * n + f.depth[3];
        const Vec3 q = backward_map(r, c, {x, y, z});
        for (int m = 0; m < 3; ++m)
          EXPECT_NEAR(p[m], q[m], 1e-9) << view[0] << "," << view[1] << "," << view[2] << " axis " << m;
      }
    // Footprints: slice n's voxel (p_i, p_j) sits at u = p_i - offset - shear n.
    const double last = d[f.principal] - 1.0;
    for (const double n : {0.0, last})
      for (int a = 0; a < 2; ++a) {
        const double extent = d[a == 0 ? f.axis_i : f.axis_j] - 1.0;
        const double lo = -f.offset[a] - f.shear[a] * n, hi = extent - f.offset[a] - f.shear[a] * n;
        EXPECT_GE(lo, 0.0);
        EXPECT_LE(hi, (a == 0 ? f.width : f.height) - 1.0);
      }
  }
}

// At the six axis directions no sample is resampled (the shear and the
// warp's fractions are 0, the opacity correction's step 1), the slices are
// the ray caster's depths in its order and the arithmetic is the same: the
// image is the ray caster's bit for bit.
TEST(ShearWarpImage, AxisViewsAreTheRayCastersBitForBit) {
  const Classified c = classified("brain64");
  for (const Vec3 view : {Vec3{0, 0, 0}, Vec3{90, 0, 0}, Vec3{0, 90, 0}, Vec3{180, 0, 0}, Vec3{0, -90, 0},
                          Vec3{-90, 0, 90}})
    EXPECT_EQ(image_digest(shear_warp(c, view)), image_digest(raycast(c, view, "trilinear")))
        << view[0] << "," << view[1] << "," << view[2];
}

// Oblique views differ from the ray caster by shear-warp's two bilinear
// resamplings (slice, warp) against one trilinear: bounded below by what
// the check measured (docs/shear-warp.md: 35.1 dB the least, box64 at
// 45,30,15), with 3 dB of slack for other compilers' rounding.
TEST(ShearWarpImage, ObliqueViewsNearTheRayCaster) {
  const Classified c = classified("box64");
  for (const Vec3 view : {Vec3{30, 20, 0}, Vec3{45, 30, 15}, Vec3{10, 60, 5}}) {
    const double p = compare_images(shear_warp(c, view), raycast(c, view, "trilinear")).psnr_8bit_db;
    EXPECT_GT(p, 32.0) << view[0] << "," << view[1] << "," << view[2];
  }
}

// Run-length skipping leaves out only samples whose four taps have opacity
// exactly 0, which add exactly 0: the same image bit for bit, with samples
// skipped.
TEST(ShearWarpImage, RunLengthSkippingChangesNoPixel) {
  for (const char* vol : {"box64", "brain64"}) {
    const Classified c = classified(vol);
    for (const Vec3 view : {Vec3{0, 0, 0}, Vec3{30, 20, 0}, Vec3{45, 30, 15}, Vec3{10, 60, 5}}) {
      ShearWarpOptions rle;
      rle.rle = true;
      ShearWarpStats plain_stats, rle_stats;
      const Image plain = shear_warp(c, view, {}, &plain_stats);
      const Image skipped = shear_warp(c, view, rle, &rle_stats);
      EXPECT_EQ(image_digest(plain), image_digest(skipped)) << vol;
      EXPECT_GT(rle_stats.skipped_by_rle, 0u) << vol;
      EXPECT_LT(rle_stats.samples, plain_stats.samples) << vol;
      if (std::string(vol) == "box64") { // the box's 31^3 of 64^3: most samples are transparent
        EXPECT_LT(rle_stats.samples, plain_stats.samples / 2) << vol;
      }
    }
  }
}

// Early termination at t: once a pixel's opacity A_t >= t, what it leaves
// out is (1 - A_t) times a composite whose intensity is at most the largest
// classified intensity i_max and whose opacity is at most 1, so no C
// changes by more than (1 - t) i_max and no A by more than 1 - t (the warp
// mixes pixels with weights summing to 1, which keeps the bound). 1e-6:
// the float image's rounding.
TEST(ShearWarpImage, EarlyTerminationWithinItsBound) {
  const Classified c = classified("box64", 0.3);
  for (const double t : {0.95, 0.8}) {
    ShearWarpOptions et;
    et.termination = t;
    ShearWarpStats st;
    const Image full = shear_warp(c, {30, 20, 0});
    const Image cut = shear_warp(c, {30, 20, 0}, et, &st);
    EXPECT_GT(st.terminated, 0u);
    double worst_c = 0, worst_a = 0;
    for (uint32_t y = 0; y < full.height(); ++y)
      for (uint32_t x = 0; x < full.width(); ++x) {
        worst_c = std::max(worst_c, double(full.c(x, y)) - cut.c(x, y));
        worst_a = std::max(worst_a, double(full.a(x, y)) - cut.a(x, y));
        EXPECT_GE(full.c(x, y) + 1e-6, cut.c(x, y)); // termination only leaves out
      }
    EXPECT_LE(worst_c, (1 - t) * 1.0 + 1e-6) << t;
    EXPECT_LE(worst_a, (1 - t) + 1e-6) << t;
    EXPECT_GT(worst_c, 0.0) << t; // it did leave something out
  }
}

// A slab decomposition composited front over back is the whole frame's
// intermediate image to rounding (what a distributed formulation relies on).
TEST(ShearWarpImage, SlabsCompositedOverEachOther) {
  const Classified c = classified("brain64");
  const Vec3 view{30, 20, 0};
  const ShearWarpFactors f = shear_warp_factors(c.dims, view);
  IntermediateImage whole(f.width, f.height), front(f.width, f.height), back(f.width, f.height);
  composite_slices(c, f, {}, 0, f.slices, whole, nullptr, nullptr);
  composite_slices(c, f, {}, 0, 11, front, nullptr, nullptr);
  composite_slices(c, f, {}, 11, f.slices, back, nullptr, nullptr);
  composite_over(front, back);
  for (size_t p = 0; p < whole.c.size(); ++p) {
    EXPECT_NEAR(whole.c[p], front.c[p], 1e-12);
    EXPECT_NEAR(whole.a[p], front.a[p], 1e-12);
  }
}

// VolPack (volpack_render): pwsim's shear-warp given VolPack's choices
// (8-bit truncated voxel opacities, opacity-weighted resampling, every
// slice, truncated pixels) against VolPack's own image, three volumes at
// five views. Measured (docs/shear-warp.md): identical at the axis views,
// 53.6 dB the least at the oblique ones; the bound 50 dB leaves 3.6 dB for
// another libm's pow and floor at 8-bit boundaries.
nlohmann::json volpack(const std::string& volume, const std::string& view) {
  const std::string cmd = std::string(PWSIM_VOLPACK_RENDER) + " --volume " + volume + " --view " + view;
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
  std::string text;
  char buf[4096];
  while (pipe && fgets(buf, sizeof buf, pipe.get()))
    text += buf;
  return nlohmann::json::parse(text);
}

TEST(ShearWarpVolPack, AgreesInVolPacksChoices) {
  for (const char* vol : {"box64", "brain64", "brainsmall64"})
    for (const char* view : {"0,0,0", "30,20,0", "45,30,15", "10,60,5", "90,0,0"}) {
      const nlohmann::json r = volpack(vol, view);
      const double p = r["psnr_db"]["shear_warp_volpack_choices_vs_volpack"].get<double>();
      EXPECT_GE(p, 50.0) << vol << " " << view;
      if (std::string(view) == "0,0,0" || std::string(view) == "90,0,0") {
        EXPECT_EQ(p, 999.0) << vol << " " << view;
      }
    }
}

} // namespace
} // namespace pwsim
