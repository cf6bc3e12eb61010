// pwsim: a discrete-event simulator of the MasPar MP-1/MP-2 for studying
// what communication costs permutation-warping volume rendering.
//
// The commands' entry point, in the module the pwsim program loads
// (cli/launcher.cpp) for every command line but `--version`.
//
// Exit status: 0 success, 2 bad input or usage (one line on stderr naming
// the file, line or value), 1 internal error.
#include <cstdio>
#include <exception>
#include <iostream>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "errors.hpp"
#include "variants.hpp"

namespace {

using Subcommands = std::vector<std::pair<CLI::App*, pwsim::cli::Runner>>;

// A command line CLI11 refused: one line, exit status 2. A first word that
// names no subcommand (CLI11 says only that one is required): name it and
// the subcommands.
int usage_error(const CLI::ParseError& e, const Subcommands& subs, int argc, char** argv) {
  std::string names;
  bool known = false;
  for (const auto& [sub, run] : subs) {
    names += (names.empty() ? "" : ", ") + sub->get_name();
    known = known || (argc > 1 && sub->get_name() == argv[1]);
  }
  if (argc > 1 && argv[1][0] != '-' && !known) {
    std::cerr << "pwsim: '" << argv[1] << "' is not a subcommand (" << names << "; see pwsim --help)\n";
    return 2;
  }
  std::cerr << "pwsim: " << e.what() << " (see pwsim --help)\n";
  return 2;
}

} // namespace

extern "C" __attribute__((visibility("default"))) int pwsim_cli_main_v1(int argc, char** argv) {
  pwsim::cli::set_command_line(argc, argv);
  CLI::App app{"pwsim: the MasPar MP-1/MP-2 on SimGrid, for permutation-warping volume rendering"};
  app.set_version_flag("--version", pwsim::cli::version());
  app.require_subcommand(1);
  app.footer("Variants (--variant of render, --variants of tables): " + pwsim::variant_names() +
             ".\n`pwsim variants` describes each.");
  Subcommands subs;
  {
    CLI::App& nb = *app.add_subcommand("netbench", "X-net and router micro-benchmarks on a platform");
    subs.emplace_back(&nb, pwsim::cli::add_netbench(nb));
    CLI::App& rd = *app.add_subcommand("render", "render a scene with a variant on a simulated machine");
    subs.emplace_back(&rd, pwsim::cli::add_render(rd));
    CLI::App& tb = *app.add_subcommand("tables", "the paper's Table 4.1 / 4.2 for a volume, with figures");
    subs.emplace_back(&tb, pwsim::cli::add_tables(tb));
    CLI::App& pl = *app.add_subcommand("platform", "check a platform file and print its machine parameters");
    subs.emplace_back(&pl, pwsim::cli::add_platform(pl));
    CLI::App& vr = *app.add_subcommand("variants", "list the algorithm variants: name, description, machine models");
    subs.emplace_back(&vr, pwsim::cli::add_variants(vr));
    CLI::App& st = *app.add_subcommand("settings", "list the render settings: scene key, option, choices, default, range");
    subs.emplace_back(&st, pwsim::cli::add_settings(st));
    CLI::App& df = *app.add_subcommand("diff", "two run reports field by field: exit 0 within tolerance, 1 otherwise");
    subs.emplace_back(&df, pwsim::cli::add_diff(df));
    CLI::App& sw = *app.add_subcommand("shear-warp", "draw a scene by sequential shear-warp, beside the ray caster");
    subs.emplace_back(&sw, pwsim::cli::add_shear_warp(sw));
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return usage_error(e, subs, argc, argv);
  }
  try {
    for (auto& [sub, run] : subs)
      if (sub->parsed())
        return run();
  } catch (const pwsim::InputError& e) {
    std::cerr << "pwsim: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "pwsim: internal error: " << e.what() << "\n";
    return 1;
  }
  return 1;
}
