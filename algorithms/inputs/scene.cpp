#include "scene.hpp"

#include <cmath>
#include <filesystem>
#include <set>
#include <sstream>

#include <toml++/toml.h>

#include "errors.hpp"

namespace pwsim {

namespace {

struct Ctx {
  std::string file;
  std::string at(const toml::node& n) const {
    return file + ":" + std::to_string(n.source().begin.line) + ": ";
  }
};

void only_keys(const Ctx& cx, const toml::table& t, const std::string& section, const std::set<std::string>& allowed) {
  for (const auto& [k, v] : t)
    if (!allowed.count(std::string(k.str()))) {
      std::string list;
      for (const auto& a : allowed)
        list += (list.empty() ? "" : ", ") + a;
      throw InputError(cx.at(v) + "unknown key '" + std::string(k.str()) + "' in " + section + " (known: " + list +
                       ")");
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

void read_volume(const Ctx& cx, const toml::table& root, const std::string& path, Scene& s) {
  const auto* vol = section(cx, root, "volume");
  if (!vol)
    throw InputError(path + ": the scene has no [volume] section");
  only_keys(cx, *vol, "[volume]", {"source", "dims", "type", "threshold"});
  const toml::node* src = vol->get("source");
  if (!src)
    throw InputError(cx.at(*root.get("volume")) + "[volume] needs source = \"box64\" or a file path");
  s.volume_source = text(cx, *src, "source");
  if (!is_builtin_volume(s.volume_source) && !std::filesystem::path(s.volume_source).is_absolute())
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

void read_render(const Ctx& cx, const toml::table& root, Scene& s) {
  const auto* r = section(cx, root, "render");
  if (!r)
    return;
  only_keys(cx, *r, "[render]",
            {"filter", "halo", "schedule", "slack", "dynamic_nodes", "early_termination", "node_sampling",
             "node_order", "surrounding_voxels"});
  if (const auto* et = r->get("early_termination")) {
    s.early_termination = number(cx, *et, "early_termination");
    if (s.early_termination <= 0 || s.early_termination > 1)
      throw InputError(cx.at(*et) + "early_termination must be in (0, 1] (1 = off)");
  }
  if (const auto* k = r->get("slack"))
    s.slack = whole(cx, *k, "slack", 1, 1e6);
  if (const auto* k = r->get("dynamic_nodes"))
    s.dynamic_nodes = whole(cx, *k, "dynamic_nodes", 1, 1e6);
  if (const auto* sch = r->get("schedule"))
    s.schedule = choice(cx, *sch, "schedule", {"natural", "coloured"});
  if (const auto* f = r->get("filter"))
    s.filter = choice(cx, *f, "filter", {"trilinear", "nearest", "tricubic"});
  if (const auto* h = r->get("halo"))
    s.halo = whole(cx, *h, "halo", 1, 16);
  if (const auto* n = r->get("node_sampling"))
    s.node_sampling = choice(cx, *n, "node_sampling", {"centre", "exact"});
  if (const auto* n = r->get("node_order"))
    s.node_order = choice(cx, *n, "node_order", {"given", "size"});
  if (const auto* n = r->get("surrounding_voxels"))
    s.surrounding_voxels = choice(cx, *n, "surrounding_voxels", {"stored", "fetched"});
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
    shade.ambient = number(cx, *a, "ambient");
  if (const auto* d = sh->get("diffuse"))
    shade.diffuse = number(cx, *d, "diffuse");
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
      light.intensity = number(cx, *in, "intensity");
    shade.lights.push_back(light);
  }
  s.shading = shade;
}

} // namespace

Scene load_scene(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw InputError("cannot read scene file '" + path + "'");
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw InputError(path + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
  const Ctx cx{path};
  Scene s;
  s.file = path;
  only_keys(cx, root, "the scene", {"volume", "classification", "view", "render", "shading"});
  read_volume(cx, root, path, s);
  read_classification_and_view(cx, root, s);
  read_render(cx, root, s);
  read_shading(cx, root, s);
  return s;
}

} // namespace pwsim
