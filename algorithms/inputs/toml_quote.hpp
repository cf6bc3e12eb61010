// A string as a TOML basic string, for the scene reader's --set values and
// the scene writer (internal to algorithms/inputs).
#pragma once

#include <cstdio>
#include <string>

namespace pwsim {

// A TOML basic string.
inline std::string toml_quoted(const std::string& s) {
  std::string q = "\"";
  for (char c : s) {
    char esc[8];
    if (c == '"' || c == '\\')
      q += std::string("\\") + c;
    else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      q += (std::snprintf(esc, sizeof esc, "\\u%04x", static_cast<unsigned char>(c)), esc);
    else
      q += c;
  }
  return q + "\"";
}

} // namespace pwsim
