// SimGrid's unit syntax for times, bandwidths and speeds, as the platform
// files use it (platform_spec.hpp).
#include <charconv>
#include <cctype>
#include <cmath>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "platform_spec.hpp"

namespace pwsim {

namespace {

struct Unit {
  std::string_view suffix;
  double scale;
};

double parse_with_units(std::string_view text, const std::vector<Unit>& units, const char* what) {
  size_t i = 0;
  while (i < text.size() && (std::isdigit(static_cast<unsigned char>(text[i])) || text[i] == '.' ||
                             text[i] == 'e' || text[i] == 'E' || text[i] == '-' || text[i] == '+'))
    ++i;
  // "e" may begin a unit-less tail only if no digits follow; keep it simple:
  // the numeric part must parse entirely.
  double v = 0;
  const auto num = text.substr(0, i);
  const auto [ptr, ec] = std::from_chars(num.data(), num.data() + num.size(), v);
  if (num.empty() || ec != std::errc() || ptr != num.data() + num.size())
    throw std::invalid_argument(std::string("not a number with a ") + what + " unit");
  const auto unit = text.substr(i);
  for (const auto& u : units)
    if (unit == u.suffix) {
      const double r = v * u.scale;
      if (!std::isfinite(r) || r < 0)
        throw std::invalid_argument("must be finite and not negative");
      return r;
    }
  throw std::invalid_argument(std::string("unknown or missing ") + what + " unit '" + std::string(unit) + "'");
}

} // namespace

double parse_time_s(std::string_view text) {
  static const std::vector<Unit> u{{"s", 1},     {"ms", 1e-3}, {"us", 1e-6}, {"ns", 1e-9},
                                   {"ps", 1e-12}, {"m", 60},    {"h", 3600}};
  return parse_with_units(text, u, "time");
}

double parse_bandwidth_Bps(std::string_view text) {
  static const std::vector<Unit> u{
      {"Bps", 1},          {"kBps", 1e3},        {"KBps", 1e3},          {"MBps", 1e6},
      {"GBps", 1e9},       {"TBps", 1e12},       {"KiBps", 1024.0},      {"MiBps", 1048576.0},
      {"GiBps", 1073741824.0}, {"bps", 0.125},   {"kbps", 125},          {"Kbps", 125},
      {"Mbps", 125e3},     {"Gbps", 125e6},      {"Tbps", 125e9},        {"Kibps", 128.0},
      {"Mibps", 131072.0}, {"Gibps", 134217728.0}};
  return parse_with_units(text, u, "bandwidth");
}

double parse_speed_flops(std::string_view text) {
  static const std::vector<Unit> u{{"f", 1},       {"flops", 1},  {"kf", 1e3},   {"Kf", 1e3},
                                   {"Mf", 1e6},    {"Gf", 1e9},   {"Tf", 1e12},  {"kflops", 1e3},
                                   {"Mflops", 1e6}, {"Gflops", 1e9}, {"Tflops", 1e12}};
  return parse_with_units(text, u, "speed");
}

} // namespace pwsim
