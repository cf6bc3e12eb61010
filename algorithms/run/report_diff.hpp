// Field-by-field differences of two JSON documents: two run reports for
// `pwsim diff`, the golden file and the current numbers for
// tests/golden/regress.py (which runs `pwsim diff --any-json`).
//
// A field is a leaf of the document, named by its path: object keys joined
// by ".", array elements as "[i]" ("time_s.total", "skipped_stages[0].why").
// An array of numbers is one field ("view_deg", "nodes_per_pe.after_balancing"):
// equal lengths and every element within the field's tolerance.
//
// Numbers compare by their relative change (b - a) / max(|a|, |b|) (0 when
// both are 0): within tolerance when its size is at most the field's
// relative tolerance. Strings, booleans, nulls and a change of type compare
// exactly. A key in one document only is a difference; a subtree in one
// only is reported once, by its path.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace pwsim {

// Relative tolerances by path. Rules are tried in order; the first whose
// glob matches the whole path, or the path of an object or array the field
// is in, gives the tolerance (nullopt: the field is ignored, neither
// compared nor reported); a path no rule matches gets `default_rel`.
// Globs: "*" any run of characters (dots and brackets too), "?" one
// character, anything else itself.
struct ToleranceRule {
  std::string glob;
  std::optional<double> rel;
};

struct Tolerances {
  double default_rel = 0;
  std::vector<ToleranceRule> rules;
  // nullopt: ignored.
  std::optional<double> for_path(const std::string& path) const;
};

bool glob_match(const std::string& glob, const std::string& text);

// A tolerance file: a JSON object, path glob -> relative tolerance (a
// number >= 0) or "ignore", tried in the file's order. InputError naming
// `what` (the file) on anything else.
std::vector<ToleranceRule> parse_tolerance_rules(const std::string& text, const std::string& what);
std::vector<ToleranceRule> read_tolerance_rules(const std::string& path);

// What two runs of the same inputs always differ in, ignored by `pwsim
// diff` when it compares run reports (after the rules of --tolerances, so
// a file can still give them a tolerance): the wall-clock fields, the
// output file names, the command line and the build.
const std::vector<ToleranceRule>& report_run_specific_rules();

struct FieldDiff {
  enum class Kind { changed, only_in_a, only_in_b };
  Kind kind = Kind::changed;
  std::string path;
  std::string a, b;                  // the values as JSON text (the worst element of a number array)
  std::optional<double> rel_change;  // both numbers: (b - a) / max(|a|, |b|)
  double tolerance = 0;
  bool within = false;               // a number change within its tolerance
  std::string detail;                // number arrays: "3 of 4096 numbers differ, the largest at [12]"
};

struct ReportDiff {
  std::vector<FieldDiff> fields; // in path order (keys sorted, array elements by index)
  uint64_t compared = 0;         // fields compared (present in both)
  uint64_t ignored = 0;          // fields skipped by an "ignore" rule
  bool within_tolerance() const;
  uint64_t count(FieldDiff::Kind k, bool within = false) const;
};

ReportDiff diff_json(const nlohmann::json& a, const nlohmann::json& b, const Tolerances& t);

// One line per difference ("! " beyond tolerance, "~ " within, "- " only
// in A, "+ " only in B), then a summary line.
std::string format_diff(const ReportDiff& d, const std::string& name_a, const std::string& name_b);

// A JSON document from a file; InputError naming the file when it cannot
// be read or parsed. With `require_report`, also unless it is a pwsim run
// report (an object with "pwsim_version" and "time_s").
nlohmann::json read_json_document(const std::string& path, bool require_report);

} // namespace pwsim
