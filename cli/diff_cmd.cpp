// `pwsim diff A.json B.json`: two run reports field by field
// (algorithms/run/report_diff.hpp). Exit status 0 when they agree within
// tolerance, 1 when they do not, 2 for an unreadable file or one that is not
// a pwsim run report (docs/conventions.md, "pwsim diff").
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "report_diff.hpp"

namespace pwsim::cli {

namespace {

struct DiffArgs {
  std::string a, b;
  double rel = 1e-9;
  std::string tolerances;
  bool any_json = false;
};

Tolerances tolerances(const DiffArgs& args) {
  Tolerances t;
  t.default_rel = args.rel;
  if (!args.tolerances.empty())
    t.rules = read_tolerance_rules(args.tolerances);
  if (!args.any_json)
    for (const auto& r : report_run_specific_rules())
      t.rules.push_back(r);
  return t;
}

int run(const DiffArgs& args) {
  const Tolerances t = tolerances(args);
  const auto a = read_json_document(args.a, !args.any_json);
  const auto b = read_json_document(args.b, !args.any_json);
  const ReportDiff d = diff_json(a, b, t);
  std::fputs(format_diff(d, args.a, args.b).c_str(), stdout);
  return d.within_tolerance() ? 0 : 1;
}

} // namespace

Runner add_diff(CLI::App& app) {
  auto a = std::make_shared<DiffArgs>();
  app.add_option("a", a->a, "the first run report (JSON)")->required();
  app.add_option("b", a->b, "the second run report (JSON)")->required();
  app.add_option("--rel", a->rel, "relative tolerance of a number no --tolerances rule matches")
      ->check(finite_number(0.0))
      ->capture_default_str();
  app.add_option("--tolerances", a->tolerances,
                 "JSON file {\"path glob\": relative tolerance or \"ignore\"}, the first matching rule applies");
  app.add_flag("--any-json", a->any_json,
               "compare any two JSON documents (not only run reports), without the run-specific ignores");
  app.footer("Exit status: 0 within tolerance, 1 beyond it (or keys in one file only), 2 bad input.\n"
             "Run reports: wall-clock fields, output file names, the command line and the build are ignored\n"
             "unless a --tolerances rule names them.");
  return [a] { return run(*a); };
}

} // namespace pwsim::cli
