#include "simgrid_settings.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <vector>

#include "errors.hpp"
#include "numbers.hpp"

namespace pwsim {

namespace {

struct Rule {
  std::function<bool(const std::string&)> accepts;
  std::string expected; // what the message says a value must be
};

Rule number_in(double lo, bool lo_open, double hi, const std::string& expected) {
  return {[=](const std::string& v) {
            double x = 0;
            return parse_finite(v, x) && (lo_open ? x > lo : x >= lo) && x <= hi;
          },
          expected};
}

Rule one_of(std::vector<std::string> values, const std::string& why) {
  std::string list;
  for (const auto& v : values)
    list += (list.empty() ? "" : ", ") + v;
  return {[values](const std::string& v) {
            for (const auto& a : values)
              if (v == a)
                return true;
            return false;
          },
          "one of " + list + why};
}

// SMPI's piecewise factors, "SIZE:FACTOR[:...];...": every number after a
// size must be finite and > 0 (a negative one ran shorter or aborted).
Rule piecewise_factors() {
  return {[](const std::string& v) {
            size_t from = 0;
            while (from <= v.size()) {
              const size_t to = std::min(v.find(';', from), v.size());
              const std::string entry = v.substr(from, to - from);
              from = to + 1;
              size_t f = entry.find(':');
              if (f == std::string::npos)
                return false;
              while (f != std::string::npos) {
                const size_t g = entry.find(':', f + 1);
                double x = 0;
                if (!parse_finite(entry.substr(f + 1, g == std::string::npos ? std::string::npos : g - f - 1), x) ||
                    x <= 0)
                  return false;
                f = g;
              }
            }
            return true;
          },
          "SIZE:FACTOR;... with every factor a number > 0"};
}

// The settings whose bad values were seen to stop SimGrid 3.32 or to run
// silently wrong (measured: hang, SIGSEGV, SIGFPE, abort, a shorter time),
// with the values it runs with. Not every SimGrid setting: the others are
// SimGrid's to check.
const std::map<std::string, Rule>& rules() {
  static const std::map<std::string, Rule> r{
      {"surf/precision", number_in(0, true, 1e-2, "a number in (0, 0.01] (seconds)")},
      {"maxmin/precision", number_in(0, true, 1e-2, "a number in (0, 0.01]")},
      {"network/latency-factor", number_in(0, true, 1e6, "a number in (0, 1e6]")},
      {"network/bandwidth-factor", number_in(0, true, 1e6, "a number in (0, 1e6]")},
      {"network/weight-S", number_in(0, false, 1e12, "a number in [0, 1e12]")},
      {"network/TCP-gamma", number_in(0, true, 1e300, "a positive number")},
      {"contexts/stack-size", number_in(64, false, 1 << 22, "a size in KiB, 64 to 4194304")},
      {"maxmin/concurrency-limit",
       {[](const std::string& v) {
          double x = 0;
          return parse_finite(v, x) && x == std::floor(x) && (x == -1 || x >= 1);
        },
        "-1 (no limit) or a whole number >= 1"}},
      {"smpi/lat-factor", piecewise_factors()},
      {"smpi/bw-factor", piecewise_factors()},
      {"network/model", one_of({"CM02", "LV08", "SMPI", "IB"}, " (Constant and ns-3 stop SimGrid 3.32 on these platforms)")},
      {"cpu/model", one_of({"Cas01"}, "")},
      {"host/model", one_of({"default", "compound", "ptask_L07"}, "")},
  };
  return r;
}

} // namespace

void check_simgrid_setting(const std::string& name, const std::string& value, const std::string& where) {
  const auto it = rules().find(name);
  if (it != rules().end() && !it->second.accepts(value))
    throw InputError(where + ": SimGrid setting " + name + " = '" + value + "' must be " + it->second.expected);
}

void check_simgrid_cfg(const std::string& setting, const std::string& where) {
  // SimGrid reads one --cfg as several settings, split where it splits
  // them (spaces, tabs, newlines and commas): each is checked.
  size_t from = 0;
  bool any = false;
  while (from <= setting.size()) {
    const size_t to = std::min(setting.find_first_of(" \t\n,", from), setting.size());
    const std::string piece = setting.substr(from, to - from);
    from = to + 1;
    if (piece.empty())
      continue;
    any = true;
    const auto colon = piece.find(':');
    if (colon == std::string::npos || colon == 0)
      throw InputError(where + ": a SimGrid setting is NAME:VALUE, e.g. network/model:CM02 (pwsim render --cfg)");
    check_simgrid_setting(piece.substr(0, colon), piece.substr(colon + 1), where);
  }
  if (!any)
    throw InputError(where + ": a SimGrid setting is NAME:VALUE, e.g. network/model:CM02 (pwsim render --cfg)");
}

} // namespace pwsim
