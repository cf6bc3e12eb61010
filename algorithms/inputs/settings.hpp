// The render settings, each declared once (settings.cpp): its scene key in
// [render], its command-line option, its type (a choice of names, a whole
// number or a real number), its choices with their help, its default, unit
// and range. From that one declaration come the scene reader and the
// `--dump-scene` writer (scene.cpp), the `render` and `tables` options
// (sugar over --set, cli/setting_options.cpp), the range check and its
// one-line error (with the nearest known name or choice), the report's
// rerun.scene, `pwsim settings [--json]`, and where the setting acts
// (SettingScope): a run none of whose frames it acts on is refused when
// the setting is given a value other than its default (admission.hpp).
//
// Adding a render setting: a field of RenderSettings, its row in
// settings.cpp (with where it acts), and the code where it acts
// (docs/architecture.md).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "filter.hpp"

namespace pwsim {

// The choices' order is their declaration's (settings.cpp).
enum class Schedule : uint8_t { natural, coloured };
enum class NodeSampling : uint8_t { centre, exact };
enum class NodeOrder : uint8_t { given, size };
enum class SurroundingVoxels : uint8_t { stored, fetched };
enum class StaticBalancing : uint8_t { serial, passes };

// The [render] section of a scene, parsed: enums, not strings.
struct RenderSettings {
  Filter filter = Filter::trilinear;
  uint32_t halo = 3;
  double early_termination = 1.0;
  uint32_t slack = 4;
  uint32_t dynamic_nodes = 2;
  Schedule schedule = Schedule::coloured;
  NodeSampling node_sampling = NodeSampling::centre;
  NodeOrder node_order = NodeOrder::given;
  SurroundingVoxels surrounding_voxels = SurroundingVoxels::stored;
  StaticBalancing static_balancing = StaticBalancing::serial;
};

struct SettingChoice {
  std::string_view name;
  std::string_view help;
};

enum class SettingKind : uint8_t { choice, whole, real };

// Where a setting acts: the kinds of registry rows whose programs read it
// (a row is of one kind: every voxel a virtual processor, i.e. no octree;
// or an octree with no, static or dynamic balancing), on which machine
// families. The registry names the rows (admission.hpp, setting_acts).
enum RowKind : uint8_t {
  every_voxel_rows = 1,
  unbalanced_octree_rows = 2,
  static_octree_rows = 4,
  dynamic_octree_rows = 8,
  octree_rows = unbalanced_octree_rows | static_octree_rows | dynamic_octree_rows,
  every_row = every_voxel_rows | octree_rows,
};
struct SettingScope {
  uint8_t rows = every_row; // RowKind bits
  bool simd = true, mimd = true;

  bool everywhere() const { return rows == every_row && simd && mimd; }
  // "every variant"; "the octree variants with static balancing, on SIMD platforms".
  std::string words() const;
};

// One render setting. A choice is held as its index in `choices`; a number
// as itself (a whole number within [lo, hi], a real one within [lo, hi] or
// (lo, hi] when lo_open).
struct SettingDecl {
  std::string_view key;    // the scene key in [render]; --set render.KEY=VALUE
  std::string_view option; // the command-line option of render and tables ("--node-sampling")
  std::string_view help;   // one line
  SettingKind kind;
  std::vector<SettingChoice> choices; // kind == choice
  double lo = 0, hi = 0;              // kind == whole or real
  bool lo_open = false;
  std::string_view unit; // "" when it has none
  double (*get)(const RenderSettings&);
  void (*set)(RenderSettings&, double);
  SettingScope acts; // the frames whose programs read it
  // Whether a scene written out (scene_writer.cpp: --dump-scene, the
  // report's rerun.scene) holds the setting at its default value; false
  // for a setting added after reports were published, so that theirs stay
  // as they were (a scene without it reads its default).
  bool written_at_default = true;

  // The value as the scene file and the report write it: a choice's name,
  // a number as text.
  std::string text(const RenderSettings& s) const;
  // "centre or exact"; "a whole number from 1 to 16"; "in (0, 1]".
  std::string allowed() const;
};

// Every render setting, in the order `pwsim settings` lists them.
const std::vector<SettingDecl>& render_settings();
// The declaration of `key`, or nullptr.
const SettingDecl* find_setting(std::string_view key);
// Sets `key` to `value` as the scene file would write it ("exact", "8",
// "0.5"), with the scene reader's checks; InputError naming the key or the
// value otherwise.
void set_setting(RenderSettings& s, std::string_view key, std::string_view value);
// `pwsim settings --json`: every setting with its kind, choices, default,
// unit, range and where it acts.
nlohmann::json settings_json();

// The names of a setting's current choice (report fields, FrameOptions).
std::string_view schedule_name(Schedule s);
std::string_view node_sampling_name(NodeSampling s);
std::string_view node_order_name(NodeOrder s);
std::string_view surrounding_voxels_name(SurroundingVoxels s);
std::string_view static_balancing_name(StaticBalancing s);

} // namespace pwsim
