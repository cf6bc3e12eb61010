#include "setting_options.hpp"

namespace pwsim::cli {

void SettingOptions::add_to(CLI::App& app) {
  const auto& decls = render_settings();
  values_.assign(decls.size(), std::nullopt);
  app.add_option("--set", sets_,
                 "SECTION.KEY=VALUE: one scene value, as if the scene file said so (repeatable; VALUE is TOML or "
                 "a plain word: render.slack=8, render.filter=nearest, view.rotation_deg=[30,20,0]); in the "
                 "report's rerun.set; pwsim settings lists the [render] keys");
  const RenderSettings defaults;
  for (size_t i = 0; i < decls.size(); ++i) {
    const SettingDecl& d = decls[i];
    if (d.option.empty())
      continue;
    std::string help = std::string(d.help) + ": " + d.allowed();
    if (!d.unit.empty())
      help += " (" + std::string(d.unit) + ")";
    help += "; default " + d.text(defaults) + "; overrides the scene (--set render." + std::string(d.key) + ")";
    app.add_option(std::string(d.option), values_[i], help);
  }
}

std::vector<OptionSet> SettingOptions::given() const {
  std::vector<OptionSet> out;
  const auto& decls = render_settings();
  for (size_t i = 0; i < values_.size(); ++i)
    if (values_[i])
      out.push_back({std::string(decls[i].option) + " " + *values_[i],
                     "render." + std::string(decls[i].key) + "=" + *values_[i]});
  return out;
}

Scene SettingOptions::load(const std::string& scene_file) const { return load_scene(scene_file, sets_, given()); }

} // namespace pwsim::cli
