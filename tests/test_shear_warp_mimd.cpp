// Parallel shear-warp on the MIMD machines (algorithms/mimd/shear_warp_mimd.hpp):
// its image against the sequential shear-warp at several PE counts, and
// its messages and bytes against the closed form of the compositing tree.
#include <cmath>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "harness.hpp"
#include "shear_warp_mimd.hpp"
#include "volume_io.hpp"

namespace pwsim {
namespace {

std::string platform(const std::string& name) { return test::source_path("platforms/" + name + ".xml"); }

Classified brain() {
  return classify(make_builtin_volume("brain64"), TransferFunction{{{0, 0.0}, {255, 0.1}}},
                  TransferFunction{{{0, 0.0}, {255, 1.0}}}, std::nullopt);
}

// One frame on platform `name` in a child process (SimGrid takes one
// platform a process): the largest difference from the sequential image,
// the frame's times and sends, the machine's own count of its puts and the
// tree's closed form.
nlohmann::json frame(const std::string& name, const Vec3& view) {
  return nlohmann::json::parse(test::run_isolated([=] {
    const Classified c = brain();
    Simulation sim(platform(name));
    const uint32_t pes = sim.mimd_machine().pe_count();
    MimdReport rep;
    const FrameResult r = render_shear_warp_mimd(sim, c, view, FrameOptions{}, &rep);
    const Image seq = shear_warp(c, view);
    double worst = r.image.width() == seq.width() ? 0 : 1e9;
    for (uint32_t y = 0; worst < 1e9 && y < seq.height(); ++y)
      for (uint32_t x = 0; x < seq.width(); ++x) {
        worst = std::max(worst, double(std::fabs(r.image.c(x, y) - seq.c(x, y))));
        worst = std::max(worst, double(std::fabs(r.image.a(x, y) - seq.a(x, y))));
      }
    uint64_t messages = 0, bytes = 0;
    for (const auto& s : sim.mimd_machine().pe_stats()) {
      messages += s.messages;
      bytes += s.bytes;
    }
    const ShearWarpTree t = shear_warp_tree(shear_warp_factors(c.dims, view), c.dims, pes);
    return nlohmann::json{{"pes", pes},
                          {"worst", worst},
                          {"rotation_s", r.rotation_s},
                          {"compositing_s", r.compositing_s},
                          {"sends", {r.sample_sends.messages, r.sample_sends.bytes}},
                          {"machine", {messages, bytes}},
                          {"tree", {t.messages, t.bytes}}}
        .dump();
  }));
}

// The tree composites front over back with other parentheses than the
// sequential loop: the doubles differ by rounding (1e-15 relative), the
// float image by at most one float step of a value below 1, 1e-7; 1e-6.
TEST(ShearWarpMimd, ImageIsTheSequentialOnesAtEveryPeCount) {
  for (const char* name : {"t3d-16", "dragonfly-16", "t3d-256"})
    for (const Vec3 view : {Vec3{30, 20, 0}, Vec3{10, 60, 5}}) {
      const nlohmann::json j = frame(name, view);
      EXPECT_LE(j["worst"].get<double>(), 1e-6) << name;
      EXPECT_GT(j["rotation_s"].get<double>(), 0.0) << name;
      EXPECT_GT(j["compositing_s"].get<double>(), 0.0) << name;
    }
}

// P - 1 messages (one a non-root node of the binary tree), and the bytes
// the tree's footprints give (16 a message, 8 a pixel), as the machine
// counted its puts.
TEST(ShearWarpMimd, MessagesAndBytesAreTheTreesClosedForm) {
  for (const char* name : {"t3d-16", "t3d-256"}) {
    const nlohmann::json j = frame(name, {30, 20, 0});
    const uint64_t pes = j["pes"];
    EXPECT_EQ(j["tree"][0].get<uint64_t>(), pes - 1) << name;
    EXPECT_EQ(j["sends"], j["tree"]) << name;
    EXPECT_EQ(j["machine"], j["tree"]) << name;
  }
  // 16 PEs, the axis view: every slab's footprint is the 64 x 64 slice
  // itself, so each of the 15 messages carries 16 + 64 * 64 * 8 bytes.
  const Classified c = brain();
  const ShearWarpTree axis = shear_warp_tree(shear_warp_factors(c.dims, {0, 0, 0}), c.dims, 16);
  EXPECT_EQ(axis.messages, 15u);
  EXPECT_EQ(axis.bytes, 15u * (16 + 64 * 64 * 8));
}

} // namespace
} // namespace pwsim
