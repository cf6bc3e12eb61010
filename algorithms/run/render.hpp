// One render run: scene -> volume -> classification -> the variant on the
// simulated machine -> image, checked against the sequential ray caster,
// with the run report (conventions.md "The run report").
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "image.hpp"
#include "mimd_render.hpp"
#include "scene.hpp"
#include "simulation.hpp"

namespace pwsim {

struct RenderRequest {
  Scene scene;
  std::string variant = "0";
  Fidelity fidelity = Fidelity::fast;
  bool compare_with_raycaster = true;
  const Volume* volume = nullptr; // if set, used instead of loading the scene's volume
  MimdOptions mimd;               // MIMD platforms: buffering and work stealing (its seed is in the report)
};

struct RenderOutcome {
  Image image;
  Image reference; // the ray caster's, when compared
  nlohmann::json report;
};

// The variants this build runs; others are refused with an InputError.
const std::vector<std::string>& available_variants();

Volume load_scene_volume(const Scene& s);

// Runs inside `sim` (calls Simulation::run). InputError on bad input.
RenderOutcome render(Simulation& sim, const RenderRequest& req);

} // namespace pwsim
