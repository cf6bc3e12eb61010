// Frames on a MIMD platform with one fidelity, for the tests that hold the
// fast fidelity to the reference (test_mimd_fidelity, test_mimd_fast_network).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "harness.hpp"
#include "render.hpp"
#include "simulation.hpp"

namespace pwsim::test {

// The reports of `variants` on `platform` with MIMD fidelity f (view
// 30,20,0, no ray-caster reference), in one child process.
inline nlohmann::json mimd_frames(const std::string& platform, Fidelity f, const std::string& volume,
                                  const std::vector<std::string>& variants, double threshold) {
  return nlohmann::json::parse(run_isolated([&] {
    SimulationOptions so;
    so.mimd_fidelity = f;
    Simulation sim(source_path(platform), so);
    nlohmann::json out = nlohmann::json::array();
    for (const std::string& v : variants) {
      RenderRequest req;
      req.scene.volume_source = volume;
      req.scene.view_deg = {30, 20, 0};
      req.scene.threshold = threshold;
      req.variant = v;
      req.compare_with_raycaster = false;
      out.push_back(render(sim, req).report);
    }
    return out.dump();
  }));
}

} // namespace pwsim::test
