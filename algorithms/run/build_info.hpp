// What built this pwsim, for the run report's "rerun" section
// (docs/conventions.md): its version, the git commit of its sources (found
// when CMake configured the build; "unknown" outside a git work tree), and
// the SimGrid library it runs on.
#pragma once

#include <string>

namespace pwsim {

const char* pwsim_version();
const char* pwsim_git_commit();
// The SimGrid library's version ("3.32.0"), from the library itself.
std::string simgrid_version();

} // namespace pwsim
