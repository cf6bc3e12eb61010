// Frames rendered in a child process for the tests: with a part of the
// machine free (test_attribution), or on a MIMD platform with one fidelity
// (test_mimd_fidelity, test_mimd_fast_network, which hold the fast
// fidelity to the reference).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "harness.hpp"
#include "render.hpp"
#include "simulation.hpp"

namespace pwsim::test {

// The reports of `variants` on `platform` (view 30,20,0, no ray-caster
// reference), each with `ideal` free, with the simulation's options `so`,
// in one child process.
inline nlohmann::json frame_reports(const std::string& platform, const std::string& volume,
                                    const std::vector<std::string>& variants, double threshold,
                                    const SimulationOptions& so = {}, IdealParts ideal = {}) {
  return nlohmann::json::parse(run_isolated([&] {
    Simulation sim(source_path(platform), so);
    nlohmann::json out = nlohmann::json::array();
    for (const std::string& v : variants) {
      RenderRequest req;
      req.scene.volume_source = volume;
      req.scene.view_deg = {30, 20, 0};
      req.scene.threshold = threshold;
      req.variant = v;
      req.compare_with_raycaster = false;
      req.ideal = ideal;
      out.push_back(render(sim, req).report);
    }
    return out.dump();
  }));
}

// The reports of `variants` on `platform` with MIMD fidelity f.
inline nlohmann::json mimd_frames(const std::string& platform, Fidelity f, const std::string& volume,
                                  const std::vector<std::string>& variants, double threshold) {
  SimulationOptions so;
  so.mimd_fidelity = f;
  return frame_reports(platform, volume, variants, threshold, so);
}

} // namespace pwsim::test
