// `pwsim variants`: one line per variant of the registry: its name, its
// description, and the machine models whose programs run it.
#include <cstdio>

#include "commands.hpp"
#include "variants.hpp"

namespace pwsim::cli {

Runner add_variants(CLI::App& app) {
  (void)app; // no options
  return [] {
    for (const auto& v : variant_registry())
      std::printf("%-21s %s [%s]\n", v.name.c_str(), v.description.c_str(), v.machine_models().c_str());
    return 0;
  };
}

} // namespace pwsim::cli
