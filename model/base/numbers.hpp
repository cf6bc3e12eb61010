// Numbers read from text the way every input of pwsim reads them: the
// whole text, no trailing characters, and finite (no nan, inf, or a value
// beyond a double).
#pragma once

#include <charconv>
#include <cmath>
#include <string_view>
#include <system_error>

namespace pwsim {

inline bool parse_finite(std::string_view text, double& x) {
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), x);
  return !text.empty() && ec == std::errc() && ptr == text.data() + text.size() && std::isfinite(x);
}

// a and b equal within 1e-9 of the larger (values derived by the platform
// generator and written in decimal).
inline bool relatively_close(double a, double b) {
  return std::fabs(a - b) <= 1e-9 * std::fmax(std::fabs(a), std::fabs(b));
}

} // namespace pwsim
