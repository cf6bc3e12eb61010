// The render settings' command-line options, made from their declarations
// (algorithms/inputs/settings.hpp): `--node-sampling exact` is sugar for
// `--set render.node_sampling=exact`, checked by the scene reader as the
// scene file is, its error naming the option. `render` and `tables` both
// take them.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "scene.hpp"

namespace pwsim::cli {

class SettingOptions {
public:
  // Adds every declared setting that has an option to `app`, and --set.
  void add_to(CLI::App& app);
  // The options given, in declaration order, for load_scene's `options`.
  std::vector<OptionSet> given() const;
  // The --set values given.
  const std::vector<std::string>& sets() const { return sets_; }
  // load_scene(path, sets(), given()).
  Scene load(const std::string& scene_file) const;

private:
  std::vector<std::optional<std::string>> values_; // one per declaration; nullopt when not given
  std::vector<std::string> sets_;
};

} // namespace pwsim::cli
