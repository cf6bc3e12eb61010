#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "platform_spec.hpp"
#include "simulation.hpp"

namespace pwsim::cli {

namespace {

struct PlatformArgs {
  std::string platform;
  bool list_params = false;
  bool json = false;
  std::string fidelity = "reference";
};

const char* kind_name(ParamDecl::Kind k) {
  return k == ParamDecl::Kind::integer ? "integer" : k == ParamDecl::Kind::real ? "real" : "text";
}

// --list-params --json: one object per property and family, from the same
// declarations as the text listing, and the cluster attributes that follow
// them (platforms/params.json is this output: the generator's tables).
int list_params_json() {
  nlohmann::ordered_json props = nlohmann::ordered_json::array();
  for (const auto& [family, params] : {std::pair{"simd", &platform_params()}, {"mimd", &mimd_platform_params()}})
    for (const auto& d : *params)
      props.push_back({{"name", d.name},
                       {"family", family},
                       {"kind", kind_name(d.kind)},
                       {"unit", d.unit},
                       {"meaning", d.meaning},
                       {"required", d.required}});
  nlohmann::ordered_json rules = nlohmann::ordered_json::array();
  for (const ClusterRule& r : cluster_rules()) {
    nlohmann::ordered_json times = nlohmann::ordered_json::array();
    for (std::string_view t : r.times)
      if (!t.empty())
        times.push_back(t);
    rules.push_back({{"family", r.model},
                     {"cluster", r.cluster},
                     {"attribute", r.attribute},
                     {"factor", r.factor},
                     {"times", times},
                     {"over", r.over},
                     {"unit", r.unit},
                     {"checked", r.checked},
                     {"how", r.how()}});
  }
  std::printf("%s\n", nlohmann::ordered_json{{"properties", props}, {"cluster_attributes", rules}}.dump(1).c_str());
  return 0;
}

int run(const PlatformArgs& a) {
  if (a.json && !a.list_params) {
    std::fprintf(stderr, "pwsim: platform: --json goes with --list-params\n");
    return 2;
  }
  if (a.list_params && a.json)
    return list_params_json();
  if (a.list_params) {
    std::printf("# SIMD platforms (machine_model simd, or absent)\n");
    std::printf("%-30s %-8s %-9s %s\n", "property", "kind", "unit", "meaning");
    const auto print = [](const ParamDecl& d) {
      const char* kind = kind_name(d.kind);
      std::printf("%-30s %-8s %-9s %.*s\n", std::string(d.name).c_str(), kind, std::string(d.unit).c_str(),
                  static_cast<int>(d.meaning.size()), d.meaning.data());
    };
    for (const auto& d : platform_params())
      print(d);
    std::printf("\n# MIMD platforms (machine_model mimd)\n");
    std::printf("%-30s %-8s %-9s %s\n", "property", "kind", "unit", "meaning");
    for (const auto& d : mimd_platform_params())
      print(d);
    return 0;
  }
  if (a.platform.empty()) {
    std::fprintf(stderr, "pwsim: platform: give --platform FILE or --list-params\n");
    return 2;
  }
  // Load it into SimGrid too: a file pwsim accepts must also load there.
  // --fidelity fast loads it as a fast render does (SIMD: the lean X-net).
  SimulationOptions options;
  options.lean_xnet = a.fidelity == "fast";
  Simulation sim(a.platform, options);
  const auto& s = sim.spec();
  std::printf("# %s (zone %s)\n", s.file().c_str(), s.zone_id().c_str());
  for (const auto& d : s.declared())
    if (s.props().count(std::string(d.name)))
      std::printf("%-30s %s\n", std::string(d.name).c_str(), s.props().at(std::string(d.name)).c_str());
  const auto print_cluster = [](const ClusterSpec& c) {
    std::printf("cluster %-8s %6u hosts %s0.., speed %.6g flops, link %.6g B/s, %.6g s, %s\n", c.id.c_str(), c.count,
                c.prefix.c_str(), c.speed_flops, c.bw_Bps, c.lat_s, c.sharing_policy.c_str());
  };
  for (const ClusterSpec& c : s.clusters())
    print_cluster(c);
  for (const auto& [k, v] : s.simgrid_config())
    std::printf("config %-24s %s\n", k.c_str(), v.c_str());
  return exit_after_outputs(0);
}

} // namespace

Runner add_platform(CLI::App& app) {
  auto a = std::make_shared<PlatformArgs>();
  app.add_option("--platform", a->platform, "platform XML file to check");
  app.add_flag("--list-params", a->list_params, "list every platform property the model reads, with its meaning");
  app.add_flag("--json", a->json,
               "with --list-params: print them as JSON ({\"properties\": [{name, family, kind, unit, meaning, "
               "required}], \"cluster_attributes\": [{family, cluster, attribute, factor, times, over, unit, "
               "checked, how}]})");
  app.add_option("--fidelity", a->fidelity,
                 "load the file as a render of this fidelity would: reference (the default) loads the whole file; "
                 "fast loads a SIMD file's X-net as its stand-ins and the PE hosts without their private links "
                 "(the lean X-net: what render --fidelity fast loads)")
      ->check(CLI::IsMember({"fast", "reference"}));
  return [a] { return run(*a); };
}

} // namespace pwsim::cli
