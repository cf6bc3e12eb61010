#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "machine_change.hpp"
#include "errors.hpp"
#include "netbench.hpp"
#include "simulation.hpp"

namespace pwsim::cli {

namespace {

struct NetbenchArgs {
  std::string platform;
  std::string json;
  std::string fidelity; // empty: fast on SIMD platforms, reference on MIMD ones
  std::string only = "all";
  std::vector<std::string> cfg;
  std::vector<std::string> machine; // --machine NAME=VALUE
  NetbenchOptions opt;
};

void print_header(const Simulation& sim, const NetbenchArgs& a) {
  const auto& s = sim.spec();
  const auto& cfg = s.simgrid_config();
  const auto model = cfg.count("network/model") ? cfg.at("network/model") : std::string("(SimGrid default)");
  std::printf("# pwsim %s netbench\n# platform %s: %s, %" PRId64 " PEs, %" PRId64 " router channels\n", version(),
              s.file().c_str(), s.params().machine.c_str(), s.params().pe_count, s.params().router_channels);
  std::printf("# seed %" PRIu64 ", %u bytes per PE, fidelity %s, SimGrid network/model %s\n", a.opt.seed,
              a.opt.bytes_per_pe, a.fidelity.c_str(), model.c_str());
}

// A MIMD platform's rows: its network's pairs and shifts, every PE at once.
int run_mimd_rows(Simulation& sim, const NetbenchArgs& a) {
  const auto& s = sim.spec();
  std::printf("# pwsim %s netbench\n# platform %s: %s, %" PRId64 " PEs, MIMD %s\n", version(), s.file().c_str(),
              s.params().machine.c_str(), s.params().pe_count, s.params().network_topology.c_str());
  const std::string fidelity = a.fidelity.empty() ? "reference" : a.fidelity;
  std::printf("# seed %" PRIu64 ", %u bytes per PE, every PE at once, message start-up included, fidelity %s "
              "(--only applies to SIMD platforms only)\n",
              a.opt.seed, a.opt.bytes_per_pe, fidelity.c_str());
  // The reference: one SimGrid communication a message; fast: each link
  // shared by its messages (mimd_machine.hpp). Rows "mimd" and "mimd fast".
  std::vector<BenchRow> rows;
  MimdMachine& m = sim.mimd_machine();
  for (const Fidelity f : {Fidelity::reference, Fidelity::fast}) {
    if (fidelity != "both" && fidelity != fidelity_name(f))
      continue;
    m.set_fidelity(f);
    for (BenchRow& r : run_mimd_netbench(sim, a.opt)) {
      if (f == Fidelity::fast)
        r.fidelity = "mimd fast";
      rows.push_back(std::move(r));
    }
  }
  m.set_fidelity(Fidelity::reference);
  std::printf("%-8s %-12s %-9s %9s %14s %16s %10s\n", "network", "pattern", "fidelity", "messages", "simulated_s",
              "aggregate_B/s", "wall_s");
  for (const auto& r : rows)
    std::printf("%-8s %-12s %-9s %9" PRIu64 " %14.6e %16.6e %10.4f\n", r.network.c_str(), r.pattern.c_str(),
                r.fidelity == "mimd" ? "reference" : "fast", r.messages, r.simulated_s, r.aggregate_bytes_per_s,
                r.wall_s);
  std::printf("# peak memory %.1f MB\n", static_cast<double>(peak_rss_bytes()) / 1e6);
  if (!a.json.empty())
    write_file_atomically(a.json, rows_to_json(rows).dump(2) + "\n");
  return 0;
}

// The SIMD rows of both fidelities side by side, with their relative difference.
void print_both(const std::vector<BenchRow>& ref, const std::vector<BenchRow>& fast) {
  std::printf("%-7s %-14s %9s %7s %10s %16s %16s %10s %10s %10s\n", "network", "pattern", "messages", "passes",
              "collisions", "ref_simulated_s", "fast_simulated_s", "rel_diff", "ref_wall_s", "fast_wall_s");
  double worst = 0;
  for (size_t i = 0; i < fast.size(); ++i) {
    const auto& r = ref[i];
    const auto& f = fast[i];
    const double rel = r.simulated_s > 0 ? std::fabs(f.simulated_s - r.simulated_s) / r.simulated_s : 0;
    worst = std::max(worst, rel);
    std::printf("%-7s %-14s %9" PRIu64 " %7" PRIu64 " %10" PRIu64 " %16.9e %16.9e %10.2e %10.4f %10.4f\n",
                f.network.c_str(), f.pattern.c_str(), f.messages, f.passes, f.collisions, r.simulated_s,
                f.simulated_s, rel, r.wall_s, f.wall_s);
  }
  std::printf("# largest relative difference fast vs reference: %.3e\n", worst);
}

void print_rows(const std::vector<BenchRow>& rows) {
  std::printf("%-7s %-14s %9s %7s %10s %14s %16s %10s\n", "network", "pattern", "messages", "passes", "collisions",
              "simulated_s", "aggregate_B/s", "wall_s");
  for (const auto& r : rows)
    std::printf("%-7s %-14s %9" PRIu64 " %7" PRIu64 " %10" PRIu64 " %14.6e %16.6e %10.4f\n", r.network.c_str(),
                r.pattern.c_str(), r.messages, r.passes, r.collisions, r.simulated_s, r.aggregate_bytes_per_s,
                r.wall_s);
}

int run(NetbenchArgs& a) {
  check_writable(a.json); // before the benchmarks
  a.opt.xnet = a.only != "router";
  a.opt.router = a.only != "xnet";
  SimulationOptions so;
  so.simgrid_cfg = a.cfg;
  Simulation sim(load_platform(a.platform, a.machine), so);
  // Family branch (one of two in cli/): each network has micro-benchmarks of
  // its own, the MIMD network's pairs and shifts against the SIMD X-net and
  // router rows with their two fidelities.
  if (sim.mimd())
    return run_mimd_rows(sim, a);
  if (a.fidelity.empty())
    a.fidelity = "fast";
  print_header(sim, a);
  std::vector<BenchRow> ref, fast;
  sim.run([&](Machine& m) {
    if (a.fidelity == "reference" || a.fidelity == "both") {
      m.set_fidelity(Fidelity::reference);
      ref = run_netbench(m, a.opt);
    }
    if (a.fidelity == "fast" || a.fidelity == "both") {
      m.set_fidelity(Fidelity::fast);
      fast = run_netbench(m, a.opt);
    }
  });
  if (a.fidelity == "both")
    print_both(ref, fast);
  else
    print_rows(fast.empty() ? ref : fast);
  std::printf("# peak memory %.1f MB\n", static_cast<double>(peak_rss_bytes()) / 1e6);
  if (!a.json.empty()) {
    std::vector<BenchRow> all = ref;
    all.insert(all.end(), fast.begin(), fast.end());
    write_file_atomically(a.json, rows_to_json(all).dump(2) + "\n");
  }
  return 0;
}

} // namespace

Runner add_netbench(CLI::App& app) {
  auto a = std::make_shared<NetbenchArgs>();
  app.add_option("--platform", a->platform, "platform XML file (platforms/*.xml)")->required();
  app.add_option("--json", a->json, "also write the rows as a JSON list to this file");
  app.add_option("--fidelity", a->fidelity,
                 "fast (SIMD: one SimGrid activity per link class and step; MIMD: each link shared by its messages, no SimGrid "
                 "communication), reference (one per message), or both side by side; default fast on SIMD "
                 "platforms, reference on MIMD ones")
      ->check(CLI::IsMember({"fast", "reference", "both"}));
  app.add_option("--only", a->only, "run only the xnet or the router rows")
      ->check(CLI::IsMember({"all", "xnet", "router"}))
      ->capture_default_str();
  app.add_option("--bytes", a->opt.bytes_per_pe, "payload bytes per PE and message")
      ->check(CLI::Range(1u, 1u << 20))
      ->capture_default_str();
  app.add_option("--seed", a->opt.seed, "seed of the random patterns (printed in the output)")
      ->check(seed_number())
      ->capture_default_str();
  app.add_option("--max-distance", a->opt.max_distance, "X-net shifts of distance 1..K")
      ->check(CLI::Range(1u, 64u))
      ->capture_default_str();
  app.add_option("--repeats", a->opt.random_repeats, "consecutive random permutations in the random-xN row (0: none)")
      ->check(CLI::Range(0u, 100000u))
      ->capture_default_str();
  app.add_option("--cfg", a->cfg, "SimGrid setting name:value, overriding the platform's <config> (repeatable)");
  add_machine_option(app, a->machine);
  return [a] { return run(*a); };
}

} // namespace pwsim::cli
