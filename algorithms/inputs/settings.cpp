#include "settings.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <type_traits>
#include <utility>

#include "errors.hpp"
#include "names.hpp"

namespace pwsim {

namespace {

// A field's value as the declaration holds it: a choice's index, a number.
template <auto Field>
double get_field(const RenderSettings& s) {
  const auto v = s.*Field;
  if constexpr (std::is_enum_v<decltype(v)>)
    return static_cast<double>(static_cast<int>(v));
  else
    return static_cast<double>(v);
}

template <auto Field>
void set_field(RenderSettings& s, double x) {
  using T = std::remove_cvref_t<decltype(s.*Field)>;
  if constexpr (std::is_enum_v<T>)
    s.*Field = static_cast<T>(static_cast<int>(x));
  else
    s.*Field = static_cast<T>(x);
}

template <auto Field>
SettingDecl choice(std::string_view key, std::string_view option, std::string_view help,
                   std::vector<SettingChoice> choices, SettingScope acts = {}) {
  return {key, option, help, SettingKind::choice, std::move(choices), 0, 0, false, "", get_field<Field>,
          set_field<Field>, acts};
}

template <auto Field>
SettingDecl number(SettingKind kind, std::string_view key, std::string_view option, std::string_view help, double lo,
                   double hi, bool lo_open, std::string_view unit, SettingScope acts = {}) {
  return {key, option, help, kind, {}, lo, hi, lo_open, unit, get_field<Field>, set_field<Field>, acts};
}

// The filters' choices: their names from filter.hpp (the one list both
// layers name), each with its help, in the enum's order.
std::vector<SettingChoice> filter_choices(const std::array<std::string_view, filter_names.size()>& help) {
  std::vector<SettingChoice> out;
  for (size_t i = 0; i < filter_names.size(); ++i)
    out.push_back({filter_names[i], help[i]});
  return out;
}

using R = RenderSettings;
constexpr SettingScope simd_only(uint8_t rows) { return {rows, true, false}; }
constexpr SettingScope both_families(uint8_t rows) { return {rows, true, true}; }

std::vector<SettingDecl> make_settings() {
  std::vector<SettingDecl> d;
  d.push_back(choice<&R::filter>("filter", "--filter", "the reconstruction filter; the ray caster uses the same",
                                 filter_choices({"the voxel nearest the point (1 tap)",
                                                 "the 2x2x2 cell around the point (8 taps; the paper's)",
                                                 "uniform cubic B-spline over the 4x4x4 voxels around it (64 taps)"})));
  d.push_back(number<&R::halo>(SettingKind::whole, "halo", "",
                               "voxels of neighbour data each PE keeps (plus the filter's reach)", 1, 16, false,
                               "voxels"));
  d.push_back(number<&R::early_termination>(SettingKind::real, "early_termination", "--early-termination",
                                            "stop a ray once its opacity reaches this; 1 = off", 0, 1, true, ""));
  // The SIMD programs' balancing reads slack and dynamic_nodes; the MIMD
  // ones balance by their own plan and work stealing (--steal-chunk ...).
  d.push_back(number<&R::slack>(SettingKind::whole, "slack", "--slack", "static balancing slack", 1, 1e6, false,
                                "nodes per move", simd_only(static_octree_rows)));
  d.push_back(number<&R::dynamic_nodes>(SettingKind::whole, "dynamic_nodes", "",
                                        "dynamic balancing: nodes per request", 1, 1e6, false, "nodes",
                                        simd_only(dynamic_octree_rows)));
  d.push_back(choice<&R::schedule>("schedule", "--schedule", "variant 0's VP order",
                                   {{"natural", "slot order, x fastest"},
                                    {"coloured", "edge-coloured: every step a permutation of the PEs"}},
                                   simd_only(every_voxel_rows)));
  d.push_back(choice<&R::node_sampling>(
      "node_sampling", "--node-sampling", "octree variants: how a node is sampled",
      {{"centre", "one sample per node, at its centre (the paper's; lossy for condensed nodes)"},
       {"exact", "every destination point of a node its own value"}},
      both_families(octree_rows)));
  d.push_back(choice<&R::node_order>("node_order", "--node-order", "octree variants: the order a PE visits its nodes",
                                     {{"given", "the octree's order"},
                                      {"size", "decreasing node size, largest first (the paper's proposal)"}},
                                     both_families(octree_rows)));
  d.push_back(choice<&R::surrounding_voxels>(
      "surrounding_voxels", "--surrounding-voxels",
      "octree variants: where a moved node's voxels beyond the node come from",
      {{"stored", "the voxels around the node travel and stay with it"},
       {"fetched", "fetched from the PEs holding them when a sample needs them"}},
      both_families(octree_rows)));
  SettingDecl sb = choice<&R::static_balancing>(
      "static_balancing", "--static-balancing", "static balancing: how the moves are found and made",
      {{"serial", "the paper's: the most and the fewest nodes found, one transfer at a time"},
       {"passes", "from prefix sums of the loads at once, each transfer in one of a few router passes"}},
      simd_only(static_octree_rows));
  sb.written_at_default = false;
  d.push_back(std::move(sb));
  return d;
}

std::string number_text(double x) {
  if (x == std::floor(x) && std::fabs(x) < 1e15)
    return std::to_string(static_cast<int64_t>(x));
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

template <class E>
std::string_view name_of(std::string_view key, E e) {
  return find_setting(key)->choices[static_cast<size_t>(e)].name;
}

} // namespace

std::string SettingScope::words() const {
  std::string rows_words;
  if (rows == every_row)
    rows_words = "every variant";
  else if (rows == every_voxel_rows)
    rows_words = "the variants without an octree (every voxel a virtual processor)";
  else if (rows == octree_rows)
    rows_words = "the octree variants";
  else {
    std::string kinds;
    const std::pair<uint8_t, const char*> named[] = {
        {unbalanced_octree_rows, "no"}, {static_octree_rows, "static"}, {dynamic_octree_rows, "dynamic"}};
    for (const auto& [bit, word] : named)
      if (rows & bit)
        kinds += (kinds.empty() ? "" : " or ") + std::string(word);
    rows_words = "the octree variants with " + kinds + " balancing";
    if (rows & every_voxel_rows)
      rows_words = "the variants without an octree and " + rows_words;
  }
  if (simd && !mimd)
    return rows_words + ", on SIMD platforms";
  if (mimd && !simd)
    return rows_words + ", on MIMD platforms";
  return rows_words;
}

std::string SettingDecl::text(const RenderSettings& s) const {
  const double x = get(s);
  if (kind == SettingKind::choice)
    return std::string(choices[static_cast<size_t>(x)].name);
  return number_text(x);
}

std::string SettingDecl::allowed() const {
  if (kind == SettingKind::choice) {
    std::string list;
    for (const auto& c : choices)
      list += (list.empty() ? "" : " or ") + std::string(c.name);
    return list;
  }
  if (kind == SettingKind::whole)
    return "a whole number from " + number_text(lo) + " to " + number_text(hi);
  return std::string("in ") + (lo_open ? "(" : "[") + number_text(lo) + ", " + number_text(hi) + "]";
}

const std::vector<SettingDecl>& render_settings() {
  static const std::vector<SettingDecl> decls = make_settings(); // immutable once built
  return decls;
}

const SettingDecl* find_setting(std::string_view key) {
  for (const auto& d : render_settings())
    if (d.key == key)
      return &d;
  return nullptr;
}

void set_setting(RenderSettings& s, std::string_view key, std::string_view value) {
  const SettingDecl* d = find_setting(key);
  if (!d) {
    std::vector<std::string_view> keys;
    for (const auto& k : render_settings())
      keys.push_back(k.key);
    throw InputError("unknown render setting '" + std::string(key) + "'" + did_you_mean(key, keys));
  }
  if (d->kind == SettingKind::choice) {
    std::vector<std::string_view> names;
    for (size_t i = 0; i < d->choices.size(); ++i) {
      if (d->choices[i].name == value)
        return d->set(s, static_cast<double>(i));
      names.push_back(d->choices[i].name);
    }
    throw InputError(std::string(key) + " '" + std::string(value) + "' is not " + d->allowed() +
                     did_you_mean(value, names));
  }
  double x = 0;
  const auto r = std::from_chars(value.data(), value.data() + value.size(), x);
  const bool whole = d->kind == SettingKind::whole;
  if (r.ec != std::errc() || r.ptr != value.data() + value.size() || !std::isfinite(x) ||
      (whole && x != std::floor(x)) || x > d->hi || (d->lo_open ? x <= d->lo : x < d->lo))
    throw InputError(std::string(key) + " must be " + d->allowed() + ", not '" + std::string(value) + "'");
  d->set(s, x);
}

nlohmann::json settings_json() {
  const RenderSettings defaults;
  nlohmann::json all = nlohmann::json::array();
  for (const auto& d : render_settings()) {
    static constexpr const char* kinds[] = {"choice", "whole", "real"};
    nlohmann::json j{{"key", d.key},
                     {"section", "render"},
                     {"set", "render." + std::string(d.key)},
                     {"option", d.option},
                     {"help", d.help},
                     {"kind", kinds[static_cast<int>(d.kind)]},
                     {"unit", d.unit},
                     {"allowed", d.allowed()},
                     {"acts", {{"where", d.acts.words()},
                               {"every_voxel", (d.acts.rows & every_voxel_rows) != 0},
                               {"octree_balancing", nlohmann::json::array()},
                               {"simd", d.acts.simd},
                               {"mimd", d.acts.mimd}}}};
    const std::pair<uint8_t, const char*> balancings[] = {
        {unbalanced_octree_rows, "none"}, {static_octree_rows, "static"}, {dynamic_octree_rows, "dynamic"}};
    for (const auto& [bit, name] : balancings)
      if (d.acts.rows & bit)
        j["acts"]["octree_balancing"].push_back(name);
    if (d.kind == SettingKind::choice) {
      j["default"] = d.text(defaults);
      for (const auto& c : d.choices)
        j["choices"].push_back({{"name", c.name}, {"help", c.help}});
    } else {
      j["default"] = d.get(defaults);
      j["min"] = d.lo;
      j["max"] = d.hi;
      j["min_exclusive"] = d.lo_open;
    }
    all.push_back(std::move(j));
  }
  return all;
}

std::string_view schedule_name(Schedule s) { return name_of("schedule", s); }
std::string_view node_sampling_name(NodeSampling s) { return name_of("node_sampling", s); }
std::string_view node_order_name(NodeOrder s) { return name_of("node_order", s); }
std::string_view surrounding_voxels_name(SurroundingVoxels s) { return name_of("surrounding_voxels", s); }
std::string_view static_balancing_name(StaticBalancing s) { return name_of("static_balancing", s); }

} // namespace pwsim
