// The lean X-net (model/lean_xnet.hpp): with no private link a PE, the fast
// fidelity gives the reference fidelity's frame times on the whole file to
// 1e-9 relative (the bound of Variant0.FidelitiesAgreeOnAFrame: event-date
// rounding only), and every count; the reference fidelity is refused on it.
#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "harness.hpp"
#include "render.hpp"

using namespace pwsim;
using nlohmann::json;

namespace {

json frame(const std::string& platform, const std::string& variant, Fidelity f, bool lean) {
  return json::parse(test::run_isolated([&] {
    SimulationOptions so;
    so.lean_xnet = lean;
    Simulation sim(test::source_path(platform), so);
    RenderRequest req;
    req.scene.volume_source = "box64";
    req.scene.view_deg = {30, 20, 0};
    req.variant = variant;
    req.compare_with_raycaster = false;
    req.fidelity = f;
    const auto r = render(sim, req).report;
    return json{{"time_s", r["time_s"]}, {"router", r["router"]}, {"xnet", r["xnet"]},
                {"image", r["image"]["float_digest"]}}
        .dump();
  }));
}

TEST(LeanXnet, FastOnItEqualsReferenceOnTheWholeFile) {
  for (const char* variant : {"5"}) {
    const json ref = frame("platforms/mp1-1024.xml", variant, Fidelity::reference, false);
    const json lean = frame("platforms/mp1-1024.xml", variant, Fidelity::fast, true);
    ASSERT_GT(ref["time_s"]["total"].get<double>(), 0.0) << variant;
    for (const auto& [k, v] : ref["time_s"].items()) {
      if (v.is_number()) {
        EXPECT_NEAR(lean["time_s"][k].get<double>(), v.get<double>(), 1e-9 * std::fabs(v.get<double>()))
            << variant << " " << k;
      }
    }
    EXPECT_EQ(lean["router"], ref["router"]) << variant;
    EXPECT_EQ(lean["xnet"], ref["xnet"]) << variant;
    EXPECT_EQ(lean["image"], ref["image"]) << variant;
  }
}

TEST(LeanXnet, FastOnItEqualsFastOnTheWholeFileBitForBit) {
  const json whole = frame("platforms/mp2-4096.xml", "5", Fidelity::fast, false);
  const json lean = frame("platforms/mp2-4096.xml", "5", Fidelity::fast, true);
  EXPECT_EQ(lean, whole);
}

TEST(LeanXnet, ReferenceRefusedOnIt) {
  EXPECT_THROW(frame("platforms/mp1-1024.xml", "0", Fidelity::reference, true), std::runtime_error);
}

} // namespace
