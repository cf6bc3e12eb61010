#include "machine_change.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <unistd.h>

#include <pugixml.hpp>

#include "errors.hpp"
#include "names.hpp"

namespace pwsim {

namespace {

struct Change {
  std::string given; // "NAME=VALUE"
  std::string name, value;
};

Change parse_change(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size())
    throw InputError("--machine " + text + ": expected NAME=VALUE (a platform property, or CLUSTER.bw / .lat / "
                     ".speed; pwsim platform --list-params)");
  return {text, text.substr(0, eq), text.substr(eq + 1)};
}

// The machine as the change sees it: the file's top zone and clusters.
struct Doc {
  std::string path;
  pugi::xml_document xml;
  pugi::xml_node zone;
  bool mimd = false;

  pugi::xml_node prop(const std::string& id) const {
    return zone.find_child_by_attribute("prop", "id", id.c_str());
  }
  pugi::xml_node cluster(const std::string& id) const {
    return zone.find_child_by_attribute("cluster", "id", id.c_str());
  }
  double number(const std::string& id) const { return std::strtod(prop(id).attribute("value").value(), nullptr); }
};

// The file as XML, or what PlatformSpec::load says is wrong with it.
void read_doc(const std::string& path, Doc& d) {
  (void)PlatformSpec::load(path); // the unchanged file must be a valid one
  d.path = path;
  d.xml.load_file(path.c_str(),
                  pugi::parse_default | pugi::parse_comments | pugi::parse_declaration | pugi::parse_doctype);
  d.zone = d.xml.child("platform").child("zone");
  d.mimd = std::string(d.prop("machine_model").attribute("value").as_string("simd")) == "mimd";
}

std::vector<std::string> names_of(const Doc& d) {
  std::vector<std::string> names;
  for (const auto& p : d.mimd ? mimd_platform_params() : platform_params())
    names.emplace_back(p.name);
  for (const auto& c : d.zone.children("cluster"))
    for (const char* attr : {"bw", "lat", "speed"})
      names.push_back(std::string(c.attribute("id").value()) + "." + attr);
  return names;
}

std::string text_of(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

// Sets `attr` of `node` and says, in a comment before it, that the user set it.
void set_attr(pugi::xml_node node, const char* attr, const std::string& value, const std::string& why) {
  const std::string old = node.attribute(attr).value();
  node.attribute(attr).set_value(value.c_str());
  node.parent().insert_child_before(pugi::node_comment, node).set_value(
      (" set by the user (" + why + "): " + attr + " was " + old + " ").c_str());
}

// An attribute's text as a number in `unit` (SimGrid's syntax).
double attribute_value(const char* text, std::string_view unit) {
  if (unit == "f")
    return parse_speed_flops(text);
  if (unit == "s")
    return parse_time_s(text);
  return parse_bandwidth_Bps(text) * (unit == "bps" ? 8 : 1);
}

// The cluster attributes that follow the changed property (cluster_rules(),
// the derivation the generator writes the file with), made to follow it:
// from the rule, or, in a file without one of the rule's other properties
// (an optional generator input), scaled as the property changed.
void derive(Doc& d, const Change& c, double old_value) {
  const std::string why = "--machine " + c.given;
  const double now = d.number(c.name);
  const auto number = [&](std::string_view name) { return d.number(std::string(name)); };
  for (auto cl : d.zone.children("cluster"))
    for (const ClusterRule& r : cluster_rules()) {
      const auto in = r.inputs();
      const std::string attr(r.attribute);
      if (!r.applies_to(d.mimd ? "mimd" : "simd", cl.attribute("id").value()) || !cl.attribute(attr.c_str()) ||
          std::find(in.begin(), in.end(), c.name) == in.end())
        continue;
      const bool whole = std::all_of(in.begin(), in.end(), [&](std::string_view n) { return d.prop(std::string(n)); });
      const double x = whole ? r.value(number)
                             : attribute_value(cl.attribute(attr.c_str()).value(), r.unit) *
                                   (c.name == r.over ? old_value / now : now / old_value);
      set_attr(cl, attr.c_str(), text_of(x) + std::string(r.unit), why);
    }
}

// What a --machine change cannot be: the PE grid or the network's shape
// (the clusters' hosts follow them: platforms/gen_platforms.py machine
// rewrites the file), and a cluster attribute the model checks against the
// property it follows (platform_spec.cpp; the generator writes it from
// that property: platform_writer.py). Refused naming what to change.
void refuse_structural(const Doc& d, const Change& c) {
  const std::string at = "--machine " + c.given + ": ";
  const std::string gen = "platforms/gen_platforms.py machine --base NAME";
  if (!d.mimd) {
    if (c.name == "pe_rows" || c.name == "pe_cols" || c.name == "pe_count")
      throw InputError(at + "the PE grid is not a --machine change (the X-net's hosts and the router's channels "
                       "follow it); write a platform with another grid: " + gen + " --pe-rows R --pe-cols C");
    if (c.name.starts_with("router_cluster_") || c.name == "router_channels")
      throw InputError(at + "the router clusters are not a --machine change (the router's channels follow them); "
                       "write a platform with others: " + gen + " --set router_cluster_rows=R --set "
                       "router_cluster_cols=C");
  } else {
    if (c.name == "pe_count" || c.name == "pes_per_node" || c.name == "torus_dims" ||
        c.name == "fat_tree_parameters" || c.name == "dragonfly_parameters" || c.name == "network_topology")
      throw InputError(at + "the network's shape and PEs are not a --machine change (the cluster's hosts follow "
                       "them); write a platform with another: " + gen +
                       " --set torus_dims=X,Y,Z (or fat_tree_parameters, dragonfly_parameters, pes_per_node; "
                       "another network: another base)");
  }
  const auto dot = c.name.find('.');
  if (dot == std::string::npos)
    return;
  const std::string cluster = c.name.substr(0, dot), attr = c.name.substr(dot + 1);
  const ClusterRule* r = cluster_rule(d.mimd ? "mimd" : "simd", cluster, attr);
  if (r && r->checked) {
    const std::string follows(r->inputs().front()), how = r->how();
    throw InputError(at + "cluster '" + cluster + "''s " + attr + " follows the property " + follows +
                     (how.empty() ? "" : " (" + how + ")") +
                     ", and pwsim checks that they agree; change the property: --machine " + follows + "=VALUE");
  }
}

void apply(Doc& d, const Change& c) {
  const std::vector<std::string> names = names_of(d);
  if (std::find(names.begin(), names.end(), c.name) == names.end())
    throw InputError("--machine " + c.given + ": '" + c.name + "' is not a property or cluster attribute of " +
                     d.path + " (pwsim platform --list-params; CLUSTER.bw, .lat, .speed)" +
                     did_you_mean(c.name, names));
  refuse_structural(d, c);
  const std::string why = "--machine " + c.given;
  if (const auto dot = c.name.find('.'); dot != std::string::npos) {
    set_attr(d.cluster(c.name.substr(0, dot)), c.name.substr(dot + 1).c_str(), c.value, why);
    return;
  }
  const double old_value = d.number(c.name);
  pugi::xml_node p = d.prop(c.name);
  if (!p) { // an optional property the file does not have
    p = d.zone.insert_child_before("prop", d.zone.child("cluster"));
    p.append_attribute("id").set_value(c.name.c_str());
    p.append_attribute("value").set_value("");
  }
  set_attr(p, "value", c.value, why);
  derive(d, c, old_value);
}

// A temporary file of `text`, removed by the caller (Simulation, once
// SimGrid has read it).
std::string write_temporary(const std::string& text) {
  const char* dir = std::getenv("TMPDIR");
  std::string tmpl = std::string(dir && *dir ? dir : "/tmp") + "/pwsim-machine-XXXXXX.xml";
  const int fd = mkstemps(tmpl.data(), 4);
  if (fd < 0)
    throw InputError("--machine: cannot write a temporary platform file in " + tmpl.substr(0, tmpl.rfind('/')));
  const bool ok = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  ::close(fd);
  if (!ok)
    throw InputError("--machine: cannot write the temporary platform file " + tmpl);
  return tmpl;
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
    s.replace(at, from.size(), to);
  return s;
}

} // namespace

PlatformSpec load_platform(const std::string& path, const std::vector<std::string>& changes) {
  if (changes.empty())
    return PlatformSpec::load(path);
  Doc d;
  read_doc(path, d);
  std::string all;
  for (const std::string& text : changes) {
    const Change c = parse_change(text);
    apply(d, c);
    all += (all.empty() ? "--machine " : " --machine ") + text;
  }
  std::ostringstream out;
  d.xml.save(out, "  ", pugi::format_default | pugi::format_no_declaration); // the file's own declaration is kept
  const std::string tmp = write_temporary(out.str());
  try {
    PlatformSpec s = PlatformSpec::load(tmp);
    s.file_ = path;
    s.load_path_ = tmp;
    s.changes_ = changes;
    return s;
  } catch (const InputError& e) {
    std::filesystem::remove(tmp);
    throw InputError(replace_all(e.what(), tmp, path) + " (with " + all + ")");
  }
}

} // namespace pwsim
