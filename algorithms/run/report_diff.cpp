#include "report_diff.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "errors.hpp"

namespace pwsim {

namespace {

using json = nlohmann::json;

std::string key_path(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }
std::string index_path(const std::string& path, size_t i) { return path + "[" + std::to_string(i) + "]"; }

bool all_numbers(const json& j) {
  return std::all_of(j.begin(), j.end(), [](const json& e) { return e.is_number(); });
}
// Both arrays of numbers (empty ones too): one field.
bool number_arrays(const json& a, const json& b) { return a.is_array() && b.is_array() && all_numbers(a) && all_numbers(b); }

// (b - a) / max(|a|, |b|), 0 when both are 0.
double rel_change(const json& a, const json& b) {
  if (a == b)
    return 0;
  const double x = a.get<double>(), y = b.get<double>();
  const double m = std::max(std::fabs(x), std::fabs(y));
  return m > 0 ? (y - x) / m : 0.0;
}

// A value as the diff prints it: scalars as JSON, containers by their size.
std::string shown(const json& v) {
  if (v.is_object())
    return "an object of " + std::to_string(v.size()) + " keys";
  if (v.is_array() && !all_numbers(v))
    return "an array of " + std::to_string(v.size()) + " elements";
  std::string s = v.dump();
  if (s.size() > 80)
    s = s.substr(0, 77) + "...";
  return s;
}

class Differ {
public:
  Differ(const Tolerances& t, ReportDiff& out) : t_(t), out_(out) {}

  void walk(const std::string& path, const json& a, const json& b) {
    if (a.is_object() && b.is_object())
      return objects(path, a, b);
    if (number_arrays(a, b))
      return number_array(path, a, b);
    if (a.is_array() && b.is_array())
      return arrays(path, a, b);
    leaf(path, a, b);
  }

private:
  const Tolerances& t_;
  ReportDiff& out_;

  // The keys of both in sorted order (a json object keeps its keys sorted).
  void objects(const std::string& path, const json& a, const json& b) {
    auto ia = a.begin(), ib = b.begin();
    while (ia != a.end() || ib != b.end()) {
      if (ib == b.end() || (ia != a.end() && ia.key() < ib.key())) {
        one_sided(FieldDiff::Kind::only_in_a, key_path(path, ia.key()), *ia);
        ++ia;
      } else if (ia == a.end() || ib.key() < ia.key()) {
        one_sided(FieldDiff::Kind::only_in_b, key_path(path, ib.key()), *ib);
        ++ib;
      } else {
        walk(key_path(path, ia.key()), *ia, *ib);
        ++ia, ++ib;
      }
    }
  }

  void arrays(const std::string& path, const json& a, const json& b) {
    const size_t n = std::min(a.size(), b.size());
    for (size_t i = 0; i < n; ++i)
      walk(index_path(path, i), a[i], b[i]);
    for (size_t i = n; i < a.size(); ++i)
      one_sided(FieldDiff::Kind::only_in_a, index_path(path, i), a[i]);
    for (size_t i = n; i < b.size(); ++i)
      one_sided(FieldDiff::Kind::only_in_b, index_path(path, i), b[i]);
  }

  // The tolerance of a field present in both; nullopt (and counted) when ignored.
  std::optional<double> compared(const std::string& path) {
    const auto tol = t_.for_path(path);
    ++(tol ? out_.compared : out_.ignored);
    return tol;
  }

  void leaf(const std::string& path, const json& a, const json& b) {
    const auto tol = compared(path);
    if (!tol || a == b)
      return;
    FieldDiff d{FieldDiff::Kind::changed, path, shown(a), shown(b), std::nullopt, *tol, false, ""};
    if (a.is_number() && b.is_number()) {
      d.rel_change = rel_change(a, b);
      d.within = std::fabs(*d.rel_change) <= *tol;
    }
    out_.fields.push_back(d);
  }

  void number_array(const std::string& path, const json& a, const json& b) {
    const auto tol = compared(path);
    if (!tol || a == b)
      return;
    FieldDiff d{FieldDiff::Kind::changed, path, "", "", std::nullopt, *tol, false, ""};
    if (a.size() != b.size()) {
      d.detail = std::to_string(a.size()) + " -> " + std::to_string(b.size()) + " numbers";
      out_.fields.push_back(d);
      return;
    }
    size_t differ = 0, worst = 0;
    double worst_rel = -1;
    for (size_t i = 0; i < a.size(); ++i) {
      if (a[i] == b[i])
        continue;
      ++differ;
      const double r = std::fabs(rel_change(a[i], b[i]));
      if (r > worst_rel)
        worst_rel = r, worst = i;
    }
    d.a = shown(a[worst]);
    d.b = shown(b[worst]);
    d.rel_change = rel_change(a[worst], b[worst]);
    d.within = worst_rel <= *tol;
    d.detail = std::to_string(differ) + " of " + std::to_string(a.size()) + " numbers differ, the largest at [" +
               std::to_string(worst) + "]";
    out_.fields.push_back(d);
  }

  // Fields under `v` that no rule ignores; the ignored ones are counted.
  uint64_t live_fields(const std::string& path, const json& v) {
    if (v.is_object()) {
      uint64_t n = 0;
      for (const auto& [k, e] : v.items())
        n += live_fields(key_path(path, k), e);
      return n;
    }
    if (v.is_array() && !all_numbers(v)) {
      uint64_t n = 0;
      for (size_t i = 0; i < v.size(); ++i)
        n += live_fields(index_path(path, i), v[i]);
      return n;
    }
    if (t_.for_path(path))
      return 1;
    ++out_.ignored;
    return 0;
  }

  // A subtree in one document only: one difference, unless every field under it is ignored.
  void one_sided(FieldDiff::Kind kind, const std::string& path, const json& v) {
    if (live_fields(path, v) == 0)
      return;
    FieldDiff d;
    d.kind = kind;
    d.path = path;
    (kind == FieldDiff::Kind::only_in_a ? d.a : d.b) = shown(v);
    out_.fields.push_back(d);
  }
};

std::string value_line(const FieldDiff& d) {
  std::string s = d.path.empty() ? "(the document)" : d.path;
  s += ": ";
  if (!d.detail.empty())
    s += d.detail + (d.a.empty() ? "" : ": ");
  if (!d.a.empty() || !d.b.empty())
    s += d.a + " -> " + d.b;
  char buf[96];
  if (d.rel_change) {
    std::snprintf(buf, sizeof buf, " (relative change %+.3g, tolerance %g)", *d.rel_change, d.tolerance);
    s += buf;
  }
  return s;
}

std::string line(const FieldDiff& d, const std::string& name_a, const std::string& name_b) {
  switch (d.kind) {
  case FieldDiff::Kind::only_in_a:
    return "- " + d.path + ": " + d.a + " (only in " + name_a + ")";
  case FieldDiff::Kind::only_in_b:
    return "+ " + d.path + ": " + d.b + " (only in " + name_b + ")";
  case FieldDiff::Kind::changed:
    break;
  }
  return (d.within ? "~ " : "! ") + value_line(d);
}

} // namespace

bool glob_match(const std::string& g, const std::string& s) {
  size_t gi = 0, si = 0, star = std::string::npos, mark = 0;
  while (si < s.size()) {
    if (gi < g.size() && g[gi] == '*') {
      star = gi++;
      mark = si;
    } else if (gi < g.size() && (g[gi] == '?' || g[gi] == s[si])) {
      ++gi;
      ++si;
    } else if (star != std::string::npos) {
      gi = star + 1;
      si = ++mark;
    } else {
      return false;
    }
  }
  while (gi < g.size() && g[gi] == '*')
    ++gi;
  return gi == g.size();
}

std::optional<double> Tolerances::for_path(const std::string& path) const {
  // The path and the paths of the objects and arrays it is in.
  std::vector<std::string> paths{path};
  for (size_t i = path.size(); i-- > 1;)
    if (path[i] == '.' || path[i] == '[')
      paths.push_back(path.substr(0, i));
  for (const auto& r : rules)
    for (const auto& p : paths)
      if (glob_match(r.glob, p))
        return r.rel;
  return default_rel;
}

std::vector<ToleranceRule> parse_tolerance_rules(const std::string& text, const std::string& what) {
  nlohmann::ordered_json j;
  try {
    j = nlohmann::ordered_json::parse(text);
  } catch (const nlohmann::json::exception& e) { // malformed, or a number beyond a double
    throw InputError(what + ": not JSON: " + e.what());
  }
  if (!j.is_object())
    throw InputError(what + ": a tolerance file is a JSON object, {\"path glob\": relative tolerance or \"ignore\"}");
  std::vector<ToleranceRule> rules;
  for (const auto& [glob, v] : j.items()) {
    if (v.is_string() && v.get<std::string>() == "ignore")
      rules.push_back({glob, std::nullopt});
    else if (v.is_number() && std::isfinite(v.get<double>()) && v.get<double>() >= 0)
      rules.push_back({glob, v.get<double>()});
    else
      throw InputError(what + ": the tolerance of '" + glob + "' is " + v.dump() +
                       ", not a number >= 0 or \"ignore\"");
  }
  return rules;
}

std::vector<ToleranceRule> read_tolerance_rules(const std::string& path) {
  std::error_code ec;
  std::ifstream in(path, std::ios::binary);
  if (!std::filesystem::is_regular_file(path, ec) || !in)
    throw InputError("cannot read tolerance file '" + path + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_tolerance_rules(ss.str(), path);
}

const std::vector<ToleranceRule>& report_run_specific_rules() {
  static const std::vector<ToleranceRule> rules{
      {"wall_s", std::nullopt},
      {"*.wall_s", std::nullopt},
      {"raycaster.samples_per_s", std::nullopt},
      {"image.file", std::nullopt},
      {"image.float_file", std::nullopt},
      {"rerun.command_line", std::nullopt},
      {"rerun.pwsim_version", std::nullopt},
      {"rerun.git_commit", std::nullopt},
      {"rerun.simgrid_version", std::nullopt},
  };
  return rules;
}

bool ReportDiff::within_tolerance() const {
  return std::all_of(fields.begin(), fields.end(), [](const FieldDiff& d) { return d.within; });
}

uint64_t ReportDiff::count(FieldDiff::Kind k, bool within) const {
  return static_cast<uint64_t>(std::count_if(fields.begin(), fields.end(), [&](const FieldDiff& d) {
    return d.kind == k && d.within == within;
  }));
}

ReportDiff diff_json(const nlohmann::json& a, const nlohmann::json& b, const Tolerances& t) {
  ReportDiff d;
  Differ(t, d).walk("", a, b);
  return d;
}

std::string format_diff(const ReportDiff& d, const std::string& name_a, const std::string& name_b) {
  std::string out;
  for (const auto& f : d.fields)
    out += line(f, name_a, name_b) + "\n";
  const uint64_t within = d.count(FieldDiff::Kind::changed, true);
  const std::string counts = std::to_string(d.compared) + " fields compared, " + std::to_string(within) +
                             " within tolerance, " + std::to_string(d.ignored) + " ignored";
  if (d.within_tolerance())
    return out + "pwsim diff: " + name_a + " and " + name_b + " agree within tolerance (" + counts + ")\n";
  return out + "pwsim diff: " + name_a + " and " + name_b + " differ: " +
         std::to_string(d.count(FieldDiff::Kind::changed)) + " beyond tolerance, " +
         std::to_string(d.count(FieldDiff::Kind::only_in_a)) + " only in " + name_a + ", " +
         std::to_string(d.count(FieldDiff::Kind::only_in_b)) + " only in " + name_b + " (" + counts + ")\n";
}

nlohmann::json read_json_document(const std::string& path, bool require_report) {
  std::error_code ec;
  std::ifstream in(path, std::ios::binary);
  if (!std::filesystem::is_regular_file(path, ec) || !in)
    throw InputError("cannot read '" + path + "'");
  // Nesting is bounded: the comparison walks the document recursively (a
  // report nests 5 deep), and 100,000 brackets overflowed the stack.
  constexpr int max_depth = 256;
  const json::parser_callback_t bounded = [&path](int depth, json::parse_event_t, json&) {
    if (depth > max_depth)
      throw InputError(path + ": nested deeper than " + std::to_string(max_depth) + " levels: not a run report");
    return true;
  };
  json j;
  try {
    j = json::parse(in, bounded);
  } catch (const json::exception& e) { // malformed, or a number beyond a double
    throw InputError(path + ": not JSON: " + e.what());
  }
  if (require_report && !(j.is_object() && j.contains("pwsim_version") && j.contains("time_s")))
    throw InputError(path + ": not a pwsim run report (it lacks \"pwsim_version\" or \"time_s\"; --any-json "
                            "compares other JSON documents)");
  return j;
}

} // namespace pwsim
