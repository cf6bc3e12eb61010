// Error kinds that decide pwsim's exit status (docs/conventions.md, "The
// command line"):
// InputError -> 2 (bad input or usage; the message names the file, line or
// value), anything else -> 1 (an internal error).
#pragma once

#include <stdexcept>
#include <string>

namespace pwsim {

class InputError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

} // namespace pwsim
