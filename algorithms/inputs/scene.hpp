// A scene file (TOML, docs/conventions.md "The scene file"): volume,
// classification, view, filter, optional shading. Unknown or misspelt keys
// and out-of-range values are InputErrors naming the file and line.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "classify.hpp"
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
  std::string filter = "trilinear"; // or "nearest", "tricubic" (model/base/filter.hpp)
  std::optional<Shading> shading;   // present only with a [shading] section
  uint32_t halo = 3;                // [render] halo: voxels of neighbour data each PE keeps
  double early_termination = 1.0;   // [render] early_termination: opacity that ends a ray; 1 = off
  uint32_t slack = 4;               // [render] slack: static balancing, nodes per move
  uint32_t dynamic_nodes = 2;       // [render] dynamic_nodes: dynamic balancing, nodes per request
  std::string schedule = "coloured"; // [render] schedule: VP order, "natural" or "coloured"
  // [render] node_sampling: "centre", one sample per octree node (the
  // paper's, lossy for condensed nodes), or "exact", every destination
  // point of a node its own value.
  std::string node_sampling = "centre";
  // [render] node_order: the order a PE visits its nodes in, "given" (the
  // octree's) or "size" (decreasing node size, the paper's proposal).
  std::string node_order = "given";
  // [render] surrounding_voxels: what a moved node's samples read beyond
  // the node: "stored" (the voxels around it travel and stay with it) or
  // "fetched" (fetched from the PEs holding them when a point needs them).
  std::string surrounding_voxels = "stored";
  // The --set SECTION.KEY=VALUE overrides load_scene applied, as given.
  std::vector<std::string> sets;
};

// Reads a scene file ("" for none: the default scene, the volume left to
// the command line), then applies each `sets` entry "SECTION.KEY=VALUE"
// as if the file said `KEY = VALUE` in [SECTION] (VALUE is TOML, or a bare
// string: `render.filter=nearest`, `view.rotation_deg=[30,20,0]`). The
// same checks as for the file; an error in a --set names it.
Scene load_scene(const std::string& path, const std::vector<std::string>& sets = {});
// The resolved scene, every default filled in (a relative volume path made
// absolute), as TOML that load_scene reads back to the same scene; and the
// same as JSON (the run report's rerun.scene).
std::string scene_toml(const Scene& s);
nlohmann::json scene_json(const Scene& s);
// Parses "RX,RY,RZ" (degrees); InputError naming `what` if it is not three
// finite numbers.
Vec3 parse_view(const std::string& text, const std::string& what);

} // namespace pwsim
