// A scene file (TOML, docs/conventions.md "The scene file"): volume,
// classification, view, filter, optional shading. Unknown or misspelt keys
// and out-of-range values are InputErrors naming the file and line.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "classify.hpp"
#include "settings.hpp"
#include "volume_io.hpp"

namespace pwsim {

struct Scene {
  std::string file;          // the scene file ("" for a default scene)
  std::string volume_source; // built-in name or a path (resolved against the scene's folder)
  RawFormat raw;             // for .raw files
  double threshold = 0;      // a voxel whose value is <= threshold is empty
  TransferFunction opacity{{{0, 0.0}, {255, 0.1}}};
  TransferFunction intensity{{{0, 0.0}, {255, 1.0}}};
  Vec3 view_deg{0, 0, 0};
  std::optional<Shading> shading;   // present only with a [shading] section
  RenderSettings render;            // [render]: every key declared once (settings.hpp)
  // The --set SECTION.KEY=VALUE overrides load_scene applied, as given.
  std::vector<std::string> sets;
};

// Reads a scene file ("" for none: the default scene, the volume left to
// the command line), then applies each `sets` entry "SECTION.KEY=VALUE"
// as if the file said `KEY = VALUE` in [SECTION] (VALUE is TOML, or a bare
// string: `render.filter=nearest`, `view.rotation_deg=[30,20,0]`). The
// same checks as for the file; an error in a --set names it.
//
// `options` are the command line's setting options (cli/setting_options),
// each {option as given, "SECTION.KEY=VALUE"}: applied after the sets, with
// the same checks, an error naming the option. They are not kept in `sets`.
struct OptionSet {
  std::string given; // "--slack 0"
  std::string set;   // "render.slack=0"
};
Scene load_scene(const std::string& path, const std::vector<std::string>& sets = {},
                 const std::vector<OptionSet>& options = {});
// The resolved scene, every default filled in (a relative volume path made
// absolute), as TOML that load_scene reads back to the same scene; and the
// same as JSON (the run report's rerun.scene).
std::string scene_toml(const Scene& s);
nlohmann::json scene_json(const Scene& s);
// Parses "RX,RY,RZ" (degrees); InputError naming `what` if it is not three
// finite numbers.
Vec3 parse_view(const std::string& text, const std::string& what);

} // namespace pwsim
