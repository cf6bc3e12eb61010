#include "netbench.hpp"

#include <chrono>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "network_shapes.hpp"
#include "patterns.hpp"
#include "simulation.hpp"

namespace pwsim {

namespace {

std::vector<RouterRequest> requests_for(const std::vector<uint32_t>& dst) {
  std::vector<RouterRequest> r(dst.size());
  for (uint32_t p = 0; p < dst.size(); ++p)
    r[p] = {p, dst[p]};
  return r;
}

BenchRow make_row(const Machine& m, const NetbenchOptions& o, std::string network, std::string pattern,
                  const OpCounters& c, double wall_s) {
  BenchRow r;
  r.network = std::move(network);
  r.pattern = std::move(pattern);
  r.bytes_per_pe = o.bytes_per_pe;
  r.fidelity = std::string(fidelity_name(m.fidelity()));
  r.seed = o.seed;
  r.messages = c.messages;
  r.passes = c.passes;
  r.collisions = c.collisions;
  r.simulated_s = c.simulated_s;
  r.aggregate_bytes_per_s = c.simulated_s > 0 ? static_cast<double>(c.bytes) / c.simulated_s : 0;
  r.wall_s = wall_s;
  return r;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

} // namespace

std::vector<BenchRow> run_netbench(Machine& m, const NetbenchOptions& o) {
  std::vector<BenchRow> rows;
  const Topology& topo = m.topology();
  if (o.xnet) {
    for (uint32_t k = 1; k <= o.max_distance; ++k)
      for (Dir d : all_dirs) {
        const auto t0 = std::chrono::steady_clock::now();
        const OpCounters c = m.xnet_shift(d, k, o.bytes_per_pe);
        rows.push_back(make_row(m, o, "xnet", "shift-" + std::to_string(k) + "-" + std::string(dir_name(d)), c,
                                seconds_since(t0)));
      }
  }
  if (o.router) {
    for (const auto& name : router_pattern_names()) {
      const auto dst = router_pattern(topo, name, o.seed);
      if (!dst)
        continue; // not defined on this grid (e.g. transpose on a non-square one)
      const auto req = requests_for(*dst);
      const auto t0 = std::chrono::steady_clock::now();
      const OpCounters c = m.router_send(req, o.bytes_per_pe, "router_send");
      rows.push_back(make_row(m, o, "router", name, c, seconds_since(t0)));
    }
    {
      const auto req = requests_for(random_permutation(topo.pe_count(), o.seed));
      const auto t0 = std::chrono::steady_clock::now();
      const OpCounters c = m.router_fetch(req, o.bytes_per_pe, "router_fetch");
      rows.push_back(make_row(m, o, "router", "fetch-random", c, seconds_since(t0)));
    }
    if (o.random_repeats > 0) {
      // Consecutive random permutations, seeds seed+1 .. seed+N; the patterns
      // are drawn outside the timed loop.
      std::vector<std::vector<RouterRequest>> perms;
      for (uint32_t i = 1; i <= o.random_repeats; ++i)
        perms.push_back(requests_for(random_permutation(topo.pe_count(), o.seed + i)));
      OpCounters total;
      const auto t0 = std::chrono::steady_clock::now();
      for (const auto& req : perms)
        total.add(m.router_send(req, o.bytes_per_pe, "router_send"));
      rows.push_back(make_row(m, o, "router", "random-x" + std::to_string(o.random_repeats), total,
                              seconds_since(t0)));
    }
  }
  return rows;
}

std::vector<BenchRow> run_mimd_netbench(Simulation& sim, const NetbenchOptions& o) {
  MimdMachine& m = sim.mimd_machine();
  const uint32_t P = m.pe_count();
  std::vector<std::pair<std::string, std::vector<uint32_t>>> pats;
  std::vector<uint32_t> d(P);
  for (uint32_t p = 0; p < P; ++p)
    d[p] = (p ^ 1u) < P ? p ^ 1u : p;
  pats.emplace_back("pairs", d);
  for (uint32_t p = 0; p < P; ++p)
    d[p] = (p + 1) % P;
  pats.emplace_back("shift-1", d);
  for (uint32_t p = 0; p < P; ++p)
    d[p] = (p + P / 2) % P;
  pats.emplace_back("half", d);
  pats.emplace_back("random", random_permutation(P, o.seed));
  pats.emplace_back("all-to-one", std::vector<uint32_t>(P, 0));
  if (m.spec().dragonfly()) // half meets one group pair a group: this one meets them all (network_shapes.hpp)
    if (const auto nodes = dragonfly_bisection_nodes(m.spec().dragonfly_shape())) {
      const uint32_t per_node = P / static_cast<uint32_t>(nodes->size());
      for (uint32_t p = 0; p < P; ++p)
        d[p] = (*nodes)[p / per_node] * per_node + p % per_node;
      pats.emplace_back("bisection", d);
    }
  const std::string network = m.spec().params().network_topology; // torus, fat-tree or dragonfly
  m.set_mailboxes({"netbench"});
  constexpr uint32_t box = 0;
  std::vector<BenchRow> rows;
  for (const auto& pat : pats) {
    // Not a structured binding: clang before 16 cannot capture one in the
    // lambda below (tools/fuzz.sh builds with clang).
    const std::string& name = pat.first;
    const std::vector<uint32_t>& dst = pat.second;
    std::vector<uint32_t> incoming(P, 0);
    uint64_t messages = 0;
    for (uint32_t p = 0; p < P; ++p)
      if (dst[p] != p) {
        ++incoming[dst[p]];
        ++messages;
      }
    m.clear_stats();
    const double t0 = m.now_s();
    const auto w0 = std::chrono::steady_clock::now();
    sim.run_mimd([&](MimdMachine& mm, uint32_t pe) {
      PendingSends sends;
      if (dst[pe] != pe)
        mm.put(pe, dst[pe], box, std::make_unique<Packet>(), o.bytes_per_pe, "netbench", sends);
      for (uint32_t k = 0; k < incoming[pe]; ++k)
        mm.get(pe, box);
      mm.wait_sends(pe, sends);
    });
    double end = t0;
    for (const auto& s : m.pe_stats())
      end = std::max(end, s.finish_s);
    BenchRow r;
    r.network = network;
    r.pattern = name;
    r.bytes_per_pe = o.bytes_per_pe;
    r.fidelity = "mimd";
    r.seed = o.seed;
    r.messages = messages;
    r.simulated_s = end - t0;
    r.aggregate_bytes_per_s = r.simulated_s > 0 ? static_cast<double>(messages) * o.bytes_per_pe / r.simulated_s : 0;
    r.wall_s = seconds_since(w0);
    rows.push_back(r);
  }
  return rows;
}

nlohmann::json rows_to_json(const std::vector<BenchRow>& rows) {
  auto out = nlohmann::json::array();
  for (const auto& r : rows)
    out.push_back({{"network", r.network},
                   {"pattern", r.pattern},
                   {"bytes_per_pe", r.bytes_per_pe},
                   {"fidelity", r.fidelity},
                   {"seed", r.seed},
                   {"messages", r.messages},
                   {"passes", r.passes},
                   {"collisions", r.collisions},
                   {"simulated_s", r.simulated_s},
                   {"aggregate_bytes_per_s", r.aggregate_bytes_per_s},
                   {"wall_s", r.wall_s}});
  return out;
}

} // namespace pwsim
