// `pwsim variants`: one line per variant of the registry: its name, its
// description, and the machine models whose programs run it; `--json` every
// row's fields (what experiments/ read instead of a list of their own).
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "variants.hpp"

namespace pwsim::cli {

Runner add_variants(CLI::App& app) {
  auto json = std::make_shared<bool>(false);
  app.add_flag("--json", *json, "print the rows as JSON: name, description, machine models, octree settings, "
                                "image class, fixed settings");
  return [json] {
    if (*json) {
      std::printf("%s\n", variants_json().dump(2).c_str());
      return 0;
    }
    for (const auto& v : variant_registry())
      std::printf("%-21s %s [%s]\n", v.name.c_str(), v.description.c_str(), v.machine_models().c_str());
    return 0;
  };
}

} // namespace pwsim::cli
