#include "simgrid_settings.hpp"

#include <charconv>
#include <cmath>
#include <functional>
#include <map>
#include <system_error>

#include "errors.hpp"

namespace pwsim {

namespace {

// A number, read whole (no trailing text), or nothing.
bool read_number(const std::string& v, double& x) {
  const auto [ptr, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
  return !v.empty() && ec == std::errc() && ptr == v.data() + v.size() && std::isfinite(x);
}

struct Rule {
  std::function<bool(const std::string&)> accepts;
  std::string expected; // what the message says a value must be
};

Rule number_in(double lo, bool lo_open, double hi, const std::string& expected) {
  return {[=](const std::string& v) {
            double x = 0;
            return read_number(v, x) && (lo_open ? x > lo : x >= lo) && x <= hi;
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

// The settings whose bad values SimGrid 3.32 does not survive (measured:
// hang, SIGSEGV, SIGFPE or abort), with the values it runs with.
const std::map<std::string, Rule>& rules() {
  static const std::map<std::string, Rule> r{
      {"surf/precision", number_in(0, true, 1e-2, "a number in (0, 0.01] (seconds)")},
      {"maxmin/precision", number_in(0, true, 1e-2, "a number in (0, 0.01]")},
      {"network/latency-factor", number_in(0, true, 1e6, "a number in (0, 1e6]")},
      {"network/bandwidth-factor", number_in(0, true, 1e6, "a number in (0, 1e6]")},
      {"network/weight-S", number_in(0, false, 1e12, "a number in [0, 1e12]")},
      {"network/TCP-gamma", number_in(0, true, 1e300, "a positive number")},
      {"contexts/stack-size", number_in(64, false, 1 << 22, "a size in KiB, 64 to 4194304")},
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
  const auto colon = setting.find(':');
  if (colon == std::string::npos || colon == 0)
    throw InputError(where + ": a SimGrid setting is NAME:VALUE, e.g. network/model:CM02 (pwsim render --cfg)");
  check_simgrid_setting(setting.substr(0, colon), setting.substr(colon + 1), where);
}

} // namespace pwsim
