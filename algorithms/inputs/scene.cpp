#include "scene.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <charconv>
#include <sstream>

#include <toml++/toml.h>

#include "errors.hpp"
#include "names.hpp"
#include "toml_quote.hpp"

namespace pwsim {

namespace {

// Where a value came from: the scene file (named with its line), or a
// --set (named as it was given; apply_set parses it with that name).
struct Ctx {
  std::string file;
  bool from_set(const toml::node& n) const { return n.source().path && *n.source().path != file; }
  std::string at(const toml::node& n) const {
    if (from_set(n))
      return *n.source().path + ": ";
    return file + ":" + std::to_string(n.source().begin.line) + ": ";
  }
};

// The scene's sections, in the order they are read.
const std::set<std::string> scene_sections{"volume", "classification", "view", "render", "shading"};

void only_keys(const Ctx& cx, const toml::table& t, const std::string& section, const std::set<std::string>& allowed) {
  for (const auto& [k, v] : t)
    if (!allowed.count(std::string(k.str()))) {
      std::string list;
      for (const auto& a : allowed)
        list += (list.empty() ? "" : ", ") + a;
      throw InputError(cx.at(v) + "unknown key '" + std::string(k.str()) + "' in " + section + " (known: " + list +
                       ")" + did_you_mean(k.str(), allowed));
    }
}

double number(const Ctx& cx, const toml::node& n, const std::string& what) {
  if (const auto* i = n.as_integer())
    return static_cast<double>(i->get());
  if (const auto* f = n.as_floating_point()) {
    if (!std::isfinite(f->get()))
      throw InputError(cx.at(n) + what + " must be finite");
    return f->get();
  }
  throw InputError(cx.at(n) + what + " must be a number");
}

// Shading weights and light intensities: a negative one would darken by
// adding light.
double non_negative(const Ctx& cx, const toml::node& n, const std::string& what) {
  const double x = number(cx, n, what);
  if (x < 0)
    throw InputError(cx.at(n) + what + " must be >= 0");
  return x;
}

std::string text(const Ctx& cx, const toml::node& n, const std::string& what) {
  if (const auto* s = n.as_string())
    return s->get();
  throw InputError(cx.at(n) + what + " must be a string");
}

const toml::table* section(const Ctx& cx, const toml::table& root, const std::string& name) {
  const toml::node* n = root.get(name);
  if (!n)
    return nullptr;
  if (!n->is_table())
    throw InputError(cx.at(*n) + "[" + name + "] must be a table");
  return n->as_table();
}

Vec3 triple(const Ctx& cx, const toml::node& n, const std::string& what) {
  const auto* a = n.as_array();
  if (!a || a->size() != 3)
    throw InputError(cx.at(n) + what + " must be three numbers");
  return {number(cx, (*a)[0], what), number(cx, (*a)[1], what), number(cx, (*a)[2], what)};
}

TransferFunction points(const Ctx& cx, const toml::node& n, const std::string& what, double lo, double hi) {
  const auto* a = n.as_array();
  if (!a || a->empty())
    throw InputError(cx.at(n) + what + " must be a list of [value, output] points");
  TransferFunction tf;
  for (const auto& e : *a) {
    const auto* pt = e.as_array();
    if (!pt || pt->size() != 2)
      throw InputError(cx.at(e) + what + ": each point is [value, output]");
    const double v = number(cx, (*pt)[0], what + " value");
    const double o = number(cx, (*pt)[1], what + " output");
    if (o < lo || o > hi) {
      std::ostringstream ss;
      ss << what << " output " << o << " is outside [" << lo << ", " << hi << "]";
      throw InputError(cx.at(e) + ss.str());
    }
    if (!tf.points.empty() && v < tf.points.back().first)
      throw InputError(cx.at(e) + what + " points must be in increasing value order");
    tf.points.push_back({v, o});
  }
  return tf;
}

} // namespace

Vec3 parse_view(const std::string& t, const std::string& what) {
  Vec3 v{};
  std::stringstream ss(t);
  std::string part;
  int i = 0;
  while (std::getline(ss, part, ',')) {
    if (i >= 3)
      throw InputError(what + " '" + t + "' is not three numbers RX,RY,RZ");
    size_t used = 0;
    double x = 0;
    try {
      x = std::stod(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || part.find_first_not_of(" \t", used) != std::string::npos || !std::isfinite(x))
      throw InputError(what + " '" + t + "' is not three numbers RX,RY,RZ");
    v[i++] = x;
  }
  if (i != 3)
    throw InputError(what + " '" + t + "' is not three numbers RX,RY,RZ");
  return v;
}

namespace {

// A text value that must be one of `choices`; InputError naming the line.
std::string choice(const Ctx& cx, const toml::node& n, const char* key, std::initializer_list<const char*> choices) {
  const std::string v = text(cx, n, key);
  std::string list;
  for (const char* c : choices) {
    if (v == c)
      return v;
    list += (list.empty() ? "" : " or ") + std::string(c);
  }
  throw InputError(cx.at(n) + key + " '" + v + "' is not " + list);
}

// A scene file needs [volume] and its source; without a file (the command
// line names the volume) both are optional.
void read_volume(const Ctx& cx, const toml::table& root, const std::string& path, Scene& s) {
  const auto* vol = section(cx, root, "volume");
  if (!vol && path.empty())
    return;
  if (!vol)
    throw InputError(path + ": the scene has no [volume] section");
  only_keys(cx, *vol, "[volume]", {"source", "dims", "type", "threshold"});
  const toml::node* src = vol->get("source");
  if (!src && !path.empty())
    throw InputError(cx.at(*root.get("volume")) + "[volume] needs source = \"box64\" or a file path");
  if (src)
    s.volume_source = text(cx, *src, "source");
  // A file's relative path is relative to the file's folder; a --set one to
  // the working directory.
  if (src && !cx.from_set(*src) && !is_builtin_volume(s.volume_source) &&
      !std::filesystem::path(s.volume_source).is_absolute())
    s.volume_source = (std::filesystem::path(path).parent_path() / s.volume_source).string();
  if (const auto* d = vol->get("dims")) {
    const Vec3 t = triple(cx, *d, "dims");
    for (int i = 0; i < 3; ++i) {
      if (t[i] < 1 || t[i] > 65536 || t[i] != std::floor(t[i]))
        throw InputError(cx.at(*d) + "dims must be three whole numbers from 1 to 65536");
      s.raw.dims[i] = static_cast<uint32_t>(t[i]);
    }
  }
  if (const auto* t = vol->get("type")) {
    s.raw.type = text(cx, *t, "type");
    if (s.raw.type != "uint8" && s.raw.type != "uint16" && s.raw.type != "float32")
      throw InputError(cx.at(*t) + "type '" + s.raw.type + "' is not uint8, uint16 or float32");
  }
  if (const auto* t = vol->get("threshold"))
    s.threshold = number(cx, *t, "threshold");
}

void read_classification_and_view(const Ctx& cx, const toml::table& root, Scene& s) {
  if (const auto* cl = section(cx, root, "classification")) {
    only_keys(cx, *cl, "[classification]", {"opacity", "intensity"});
    if (const auto* o = cl->get("opacity"))
      s.opacity = points(cx, *o, "opacity", 0.0, 1.0);
    if (const auto* i = cl->get("intensity"))
      s.intensity = points(cx, *i, "intensity", 0.0, 1e30);
  }
  if (const auto* v = section(cx, root, "view")) {
    only_keys(cx, *v, "[view]", {"rotation_deg"});
    if (const auto* r = v->get("rotation_deg"))
      s.view_deg = triple(cx, *r, "rotation_deg");
  }
}

uint32_t whole(const Ctx& cx, const toml::node& n, const char* key, double lo, double hi) {
  const double x = number(cx, n, key);
  if (x < lo || x > hi || x != std::floor(x))
    throw InputError(cx.at(n) + key + " must be a whole number from " + std::to_string(uint64_t(lo)) + " to " +
                     std::to_string(uint64_t(hi)));
  return static_cast<uint32_t>(x);
}

// One declared setting's value (settings.hpp), checked as its declaration says.
double setting_value(const Ctx& cx, const toml::node& n, const SettingDecl& d) {
  const std::string key(d.key);
  if (d.kind == SettingKind::choice) {
    const std::string v = text(cx, n, key);
    std::vector<std::string_view> names;
    for (size_t i = 0; i < d.choices.size(); ++i) {
      if (d.choices[i].name == v)
        return static_cast<double>(i);
      names.push_back(d.choices[i].name);
    }
    throw InputError(cx.at(n) + key + " '" + v + "' is not " + d.allowed() + did_you_mean(v, names));
  }
  const double x = number(cx, n, key);
  const bool whole = d.kind == SettingKind::whole;
  if ((whole && x != std::floor(x)) || x > d.hi || (d.lo_open ? x <= d.lo : x < d.lo))
    throw InputError(cx.at(n) + key + " must be " + d.allowed());
  return x;
}

void read_render(const Ctx& cx, const toml::table& root, Scene& s) {
  const auto* r = section(cx, root, "render");
  if (!r)
    return;
  std::set<std::string> keys;
  for (const auto& d : render_settings())
    keys.insert(std::string(d.key));
  only_keys(cx, *r, "[render]", keys);
  for (const auto& d : render_settings())
    if (const auto* n = r->get(d.key))
      d.set(s.render, setting_value(cx, *n, d));
}

void read_shading(const Ctx& cx, const toml::table& root, Scene& s) {
  const auto* sh = section(cx, root, "shading");
  if (!sh)
    return;
  only_keys(cx, *sh, "[shading]", {"ambient", "diffuse", "lights", "mode", "normal_bits"});
  Shading shade;
  if (const auto* m = sh->get("mode"))
    shade.mode = choice(cx, *m, "mode", {"pre", "table"});
  if (const auto* b = sh->get("normal_bits")) {
    shade.normal_bits = whole(cx, *b, "normal_bits", 4, 16);
    if (shade.normal_bits % 2 != 0)
      throw InputError(cx.at(*b) + "normal_bits must be even (half of them index each axis of the normal map), not " +
                       std::to_string(shade.normal_bits));
  }
  if (const auto* a = sh->get("ambient"))
    shade.ambient = non_negative(cx, *a, "ambient");
  if (const auto* d = sh->get("diffuse"))
    shade.diffuse = non_negative(cx, *d, "diffuse");
  const auto* lights = sh->get("lights");
  if (!lights || !lights->as_array() || lights->as_array()->empty())
    throw InputError(cx.at(*root.get("shading")) + "[shading] needs lights = [{direction = [x, y, z]}, ...]");
  for (const auto& l : *lights->as_array()) {
    const auto* lt = l.as_table();
    if (!lt)
      throw InputError(cx.at(l) + "a light is a table {direction = [x, y, z], intensity = 1.0}");
    only_keys(cx, *lt, "a light", {"direction", "intensity"});
    Light light;
    if (const auto* dir = lt->get("direction"))
      light.direction = triple(cx, *dir, "direction");
    if (light.direction[0] == 0 && light.direction[1] == 0 && light.direction[2] == 0)
      throw InputError(cx.at(l) + "a light's direction must not be zero");
    if (const auto* in = lt->get("intensity"))
      light.intensity = non_negative(cx, *in, "a light's intensity");
    shade.lights.push_back(light);
  }
  s.shading = shade;
}

} // namespace

namespace {

toml::table parse_scene_file(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw InputError("cannot read scene file '" + path + "'");
  try {
    return toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw InputError(path + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
}


bool is_key(std::string_view k) {
  return !k.empty() && k.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_") ==
                           std::string_view::npos;
}

// "[SECTION]\nKEY = VALUE" parsed under the name "--set SET", so that the
// value's errors name the --set; VALUE is TOML, or else a bare string.
toml::table parse_set(const std::string& name, const std::string& section, const std::string& key,
                      const std::string& value) {
  for (const std::string& v : {value, toml_quoted(value)}) {
    try {
      toml::table t = toml::parse("[" + section + "]\n" + key + " = " + v, name);
      if (t.size() == 1 && t.get_as<toml::table>(section)->size() == 1)
        return t;
    } catch (const toml::parse_error&) {
    }
  }
  throw InputError(name + ": the value is neither TOML nor a plain string");
}

// `set` is "SECTION.KEY=VALUE"; `name` what its errors call it ("--set
// render.slack=0", "--slack 0").
void apply_set(toml::table& root, const std::string& set, const std::string& name) {
  const auto eq = set.find('=');
  const auto dot = set.find('.');
  if (eq == std::string::npos || dot == std::string::npos || dot > eq)
    throw InputError(name + ": expected SECTION.KEY=VALUE");
  const std::string section = set.substr(0, dot), key = set.substr(dot + 1, eq - dot - 1), value = set.substr(eq + 1);
  if (!scene_sections.count(section)) {
    std::string list;
    for (const auto& a : scene_sections)
      list += (list.empty() ? "" : ", ") + a;
    throw InputError(name + ": unknown section '" + section + "' (known: " + list + ")" +
                     did_you_mean(section, scene_sections));
  }
  if (!is_key(key) || value.empty())
    throw InputError(name + ": expected SECTION.KEY=VALUE");
  toml::table parsed = parse_set(name, section, key, value);
  toml::node* existing = root.get(section);
  if (!existing) {
    root.insert(section, std::move(*parsed.get_as<toml::table>(section)));
    return;
  }
  if (!existing->is_table())
    throw InputError(name + ": the scene's " + section + " is not a table");
  existing->as_table()->insert_or_assign(key, std::move(*parsed.get_as<toml::table>(section)->get(key)));
}

} // namespace

Scene load_scene(const std::string& path, const std::vector<std::string>& sets, const std::vector<OptionSet>& options) {
  toml::table root = path.empty() ? toml::table{} : parse_scene_file(path);
  for (const auto& set : sets)
    apply_set(root, set, "--set " + set);
  for (const auto& o : options)
    apply_set(root, o.set, o.given);
  const Ctx cx{path};
  Scene s;
  s.file = path;
  s.sets = sets;
  only_keys(cx, root, "the scene", scene_sections);
  read_volume(cx, root, path, s);
  read_classification_and_view(cx, root, s);
  read_render(cx, root, s);
  read_shading(cx, root, s);
  return s;
}

} // namespace pwsim
