// The resolved scene as TOML (--dump-scene) and JSON (the report's
// rerun.scene): what load_scene reads back to the same scene.
#include <charconv>
#include <filesystem>

#include <toml++/toml.h>

#include "scene.hpp"
#include "toml_quote.hpp"

namespace pwsim {

namespace {

toml::array numbers(std::initializer_list<double> xs) {
  toml::array a;
  for (double x : xs)
    a.push_back(x);
  return a;
}

toml::array points_array(const TransferFunction& tf) {
  toml::array a;
  for (const auto& [v, o] : tf.points)
    a.push_back(numbers({v, o}));
  return a;
}

// [render] as load_scene reads it: a choice by its name, a whole number
// as an integer, a real one as a float.
toml::table render_table(const RenderSettings& r) {
  const RenderSettings defaults;
  toml::table t;
  for (const auto& d : render_settings()) {
    if (!d.written_at_default && d.get(r) == d.get(defaults))
      continue; // SettingDecl::written_at_default
    if (d.kind == SettingKind::choice)
      t.insert(d.key, d.text(r));
    else if (d.kind == SettingKind::whole)
      t.insert(d.key, static_cast<int64_t>(d.get(r)));
    else
      t.insert(d.key, d.get(r));
  }
  return t;
}

// What load_scene reads, every value filled in: a relative volume path
// made absolute (a scene file's own paths are relative to its folder).
toml::table scene_table(const Scene& s) {
  std::string source = s.volume_source;
  if (!source.empty() && !is_builtin_volume(source))
    source = std::filesystem::absolute(source).lexically_normal().string();
  toml::table vol{{"source", source}, {"threshold", s.threshold}};
  if (s.raw.dims[0] || s.raw.dims[1] || s.raw.dims[2]) {
    toml::array dims;
    for (uint32_t d : s.raw.dims)
      dims.push_back(int64_t{d});
    vol.insert("dims", std::move(dims));
  }
  if (!s.raw.type.empty())
    vol.insert("type", s.raw.type);
  toml::table t{{"volume", std::move(vol)},
                {"classification", toml::table{{"opacity", points_array(s.opacity)},
                                               {"intensity", points_array(s.intensity)}}},
                {"view", toml::table{{"rotation_deg", numbers({s.view_deg[0], s.view_deg[1], s.view_deg[2]})}}},
                {"render", render_table(s.render)}};
  if (s.shading) {
    toml::array lights;
    for (const Light& l : s.shading->lights)
      lights.push_back(toml::table{{"direction", numbers({l.direction[0], l.direction[1], l.direction[2]})},
                                   {"intensity", l.intensity}});
    t.insert("shading", toml::table{{"ambient", s.shading->ambient},
                                    {"diffuse", s.shading->diffuse},
                                    {"lights", std::move(lights)},
                                    {"mode", s.shading->mode},
                                    {"normal_bits", int64_t{s.shading->normal_bits}}});
  }
  return t;
}

// A double as the shortest text that reads back to it (toml++'s own
// formatter prints 17 digits: 0.10000000000000001), with a decimal point.
std::string float_text(double x) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  std::string t(buf, r.ptr);
  if (t.find_first_of(".e") == std::string::npos)
    t += ".0";
  return t;
}

// A value of scene_table in TOML: arrays and tables inline.
std::string toml_text(const toml::node& n) {
  if (const auto* t = n.as_string())
    return toml_quoted(t->get());
  if (const auto* i = n.as_integer())
    return std::to_string(i->get());
  if (const auto* f = n.as_floating_point())
    return float_text(f->get());
  std::string out;
  if (const auto* a = n.as_array()) {
    for (const auto& e : *a)
      out += (out.empty() ? "" : ", ") + toml_text(e);
    return "[" + out + "]";
  }
  for (const auto& [k, v] : *n.as_table())
    out += (out.empty() ? "" : ", ") + std::string(k.str()) + " = " + toml_text(v);
  return "{ " + out + " }";
}

nlohmann::json json_value(const toml::node& n) {
  if (const auto* t = n.as_string())
    return t->get();
  if (const auto* i = n.as_integer())
    return i->get();
  if (const auto* f = n.as_floating_point())
    return f->get();
  nlohmann::json out;
  if (const auto* a = n.as_array()) {
    out = nlohmann::json::array();
    for (const auto& e : *a)
      out.push_back(json_value(e));
    return out;
  }
  out = nlohmann::json::object();
  for (const auto& [k, v] : *n.as_table())
    out[std::string(k.str())] = json_value(v);
  return out;
}

} // namespace

std::string scene_toml(const Scene& s) {
  std::string out;
  for (const auto& [section, t] : scene_table(s)) {
    out += (out.empty() ? "[" : "\n[") + std::string(section.str()) + "]\n";
    for (const auto& [k, v] : *t.as_table())
      out += std::string(k.str()) + " = " + toml_text(v) + "\n";
  }
  return out;
}

nlohmann::json scene_json(const Scene& s) { return json_value(scene_table(s)); }

} // namespace pwsim
