// The machine model against closed forms computed from the platform's own
// parameters (read from the XML by PlatformSpec, not from SimGrid), the
// published bandwidths, and the two fidelities against each other.
#include <cmath>
#include <functional>
#include <map>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "harness.hpp"
#include "netbench.hpp"
#include "simulation.hpp"

using namespace pwsim;
using nlohmann::json;

namespace {

// SimGrid adds event dates in doubles; with no link shared inside a step
// the flows' rates are exact, so the only error is rounding over at most a
// few thousand events: 1e-9 relative is far above it and far below any
// modelling effect (a cycle is 1/35 of a hop).
constexpr double rel_tol = 1e-9;

json netbench_json(const std::string& platform, Fidelity f, const NetbenchOptions& o) {
  return json::parse(test::run_isolated([&] {
    Simulation sim(test::source_path(platform));
    std::vector<BenchRow> rows;
    sim.run([&](Machine& m) {
      m.set_fidelity(f);
      rows = run_netbench(m, o);
    });
    return rows_to_json(rows).dump();
  }));
}

// Runs `fill` on the 1024-PE MP-1 at fidelity f, in a process of its own;
// the JSON it filled.
json on_mp1_1024(Fidelity f, const std::function<void(Machine&, json&)>& fill) {
  return json::parse(test::run_isolated([&] {
    Simulation sim(test::source_path("platforms/mp1-1024.xml"));
    json j;
    sim.run([&](Machine& m) {
      m.set_fidelity(f);
      fill(m, j);
    });
    return j.dump();
  }));
}

const json& row(const json& rows, const std::string& pattern) {
  for (const auto& r : rows)
    if (r["pattern"] == pattern)
      return r;
  throw std::runtime_error("no row " + pattern);
}

struct ClosedForm {
  double hop_s, pass_s, fetch_pass_s;
  uint32_t pes, pes_per_cluster;
};

ClosedForm closed_form(const std::string& platform, uint32_t bytes) {
  const auto s = PlatformSpec::load(test::source_path(platform));
  ClosedForm c{};
  // A hop is UP(src) + DOWN(dst): two latencies, then the bytes at the
  // link bandwidth (bit-serial: bw is one bit per clock).
  c.hop_s = 2 * s.xnet().lat_s + bytes / s.xnet().bw_Bps;
  c.pass_s = 2 * s.router().lat_s + bytes / s.router().bw_Bps;
  const double req = static_cast<double>(s.integer("router_fetch_request_bytes"));
  c.fetch_pass_s = (2 * s.router().lat_s + req / s.router().bw_Bps) + c.pass_s;
  c.pes = static_cast<uint32_t>(s.integer("pe_count"));
  c.pes_per_cluster = static_cast<uint32_t>(s.integer("router_cluster_rows") * s.integer("router_cluster_cols"));
  return c;
}

void expect_rel(double got, double want, const std::string& what) {
  EXPECT_NEAR(got, want, rel_tol * want) << what;
}

} // namespace

TEST(ClosedForm, EveryMicroBenchmarkOnTheMp1_1024) {
  const std::string platform = "platforms/mp1-1024.xml";
  NetbenchOptions o;
  o.random_repeats = 8;
  const json rows = netbench_json(platform, Fidelity::fast, o);
  const ClosedForm c = closed_form(platform, o.bytes_per_pe);
  int checked = 0;
  for (const auto& r : rows) {
    const std::string p = r["pattern"];
    const double t = r["simulated_s"];
    const uint64_t passes = r["passes"];
    if (r["network"] == "xnet") {
      const int k = std::stoi(p.substr(6)); // shift-K-D
      expect_rel(t, k * c.hop_s, p);
      EXPECT_EQ(r["collisions"], 0u);
    } else if (p == "identity" || p == "conflict-free" || p == "transpose" || p == "in-cluster") {
      // One pass per PE of a cluster, no collision.
      EXPECT_EQ(passes, c.pes_per_cluster) << p;
      EXPECT_EQ(r["collisions"], 0u) << p;
      expect_rel(t, c.pes_per_cluster * c.pass_s, p);
    } else if (p == "all-to-one") {
      EXPECT_EQ(passes, c.pes);
      expect_rel(t, c.pes * c.pass_s, p);
    } else if (p == "bit-reversal") {
      // By hand (tests/test_router_schedule.cpp, BitReversalByHand...): on
      // 32x32 PEs the 64 channels fall in 4 classes of 16 with one
      // identical permutation queue each: 31 passes, 4 x 120 collisions.
      EXPECT_EQ(passes, 31u);
      EXPECT_EQ(r["collisions"], 480u);
      expect_rel(t, passes * c.pass_s, p);
    } else if (p == "fetch-random") {
      expect_rel(t, passes * c.fetch_pass_s, p);
    } else {
      // random, random-xN: the schedule decides the passes (seeded, no
      // closed form), each pass costs the same.
      EXPECT_GT(passes, c.pes_per_cluster) << p;
      expect_rel(t, passes * c.pass_s, p);
    }
    ++checked;
  }
  EXPECT_EQ(checked, 8 * 8 + 9);
}

namespace {

json two_rows(const std::string& platform) {
  NetbenchOptions o;
  o.max_distance = 1;
  o.random_repeats = 0;
  return netbench_json(platform, Fidelity::fast, o);
}

} // namespace

// Published aggregate bandwidths (docs/machine-facts.md), 32-bit
// transfers from every PE, within 5 %.
TEST(PublishedBandwidth, Mp2_4096) {
  const json rows = two_rows("platforms/mp2-4096.xml");
  EXPECT_NEAR(row(rows, "shift-1-E")["aggregate_bytes_per_s"].get<double>(), 5.75e9, 0.05 * 5.75e9);
  EXPECT_NEAR(row(rows, "conflict-free")["aggregate_bytes_per_s"].get<double>(), 325e6, 0.05 * 325e6);
}

TEST(PublishedBandwidth, Mp1_16384) {
  const json rows = two_rows("platforms/mp1-16384.xml");
  EXPECT_NEAR(row(rows, "shift-1-E")["aggregate_bytes_per_s"].get<double>(), 23e9, 0.05 * 23e9);
  EXPECT_NEAR(row(rows, "conflict-free")["aggregate_bytes_per_s"].get<double>(), 1.28e9, 0.05 * 1.28e9);
}

TEST(PublishedBandwidth, RandomPermutationIsSlowerThanConflictFree) {
  const json rows = two_rows("platforms/mp2-4096.xml");
  const double cf = row(rows, "conflict-free")["simulated_s"];
  const double rnd = row(rows, "random")["simulated_s"];
  EXPECT_GT(rnd, 1.2 * cf);
  EXPECT_GT(row(rows, "random")["collisions"].get<uint64_t>(), 0u);
}

// docs/model.md ("Fidelities"): the fast fidelity is exact on these
// platforms (no link carries two flows in a step; one activity per link
// class), measured 1.7e-12 relative on the MP-2. So the times must agree
// to rel_tol (1e-9: rounding of the event dates only); the old 1 % (33 us
// on all-to-one) would have let a dropped latency term pass. Passes and
// collisions are not compared: both fidelities read them from the same
// schedule_router call, before the fidelity branch, so they cannot differ.
TEST(Fidelity, FastEqualsReferenceOn1024Pes) {
  NetbenchOptions o;
  o.random_repeats = 16;
  const json ref = netbench_json("platforms/mp1-1024.xml", Fidelity::reference, o);
  const json fast = netbench_json("platforms/mp1-1024.xml", Fidelity::fast, o);
  ASSERT_EQ(ref.size(), fast.size());
  for (size_t i = 0; i < ref.size(); ++i) {
    ASSERT_EQ(ref[i]["pattern"], fast[i]["pattern"]);
    const double r = ref[i]["simulated_s"], f = fast[i]["simulated_s"];
    EXPECT_GT(r, 0.0) << ref[i]["pattern"];
    EXPECT_NEAR(f, r, rel_tol * r) << ref[i]["pattern"];
  }
}

TEST(Compute, StepLastsAsLongAsTheSlowestPe) {
  for (Fidelity f : {Fidelity::reference, Fidelity::fast}) {
    const json out = on_mp1_1024(f, [](Machine& m, json& j) {
      std::vector<uint64_t> cycles(m.pe_count(), 10);
      cycles[517] = 1000; // the slowest PE
      cycles[3] = 0;      // disabled
      j["step_s"] = m.compute(cycles).simulated_s;
      j["bcast_s"] = m.acu_broadcast(2).simulated_s;
      j["reduce_s"] = m.acu_reduce(1).simulated_s;
      j["clock"] = m.clock_hz();
    });
    const auto s = PlatformSpec::load(test::source_path("platforms/mp1-1024.xml"));
    const double clock = out["clock"];
    expect_rel(out["step_s"], 1000 / clock, "compute");
    expect_rel(out["bcast_s"], 2 * s.real("acu_broadcast_cycles") / clock, "broadcast");
    expect_rel(out["reduce_s"], 10 * s.real("acu_reduce_cycles_per_level") / clock, "reduce (log2 1024 = 10)");
  }
}

// compute_one(p, c) is compute() with c at PE p and 0 elsewhere: the same
// simulated time, bit for bit, the same counts, in either fidelity, and 0
// cycles an operation of no time.
TEST(Compute, OnePeEqualsAPluralStepWithOneEntry) {
  for (Fidelity f : {Fidelity::reference, Fidelity::fast}) {
    const json out = on_mp1_1024(f, [](Machine& m, json& j) {
      std::vector<uint64_t> cycles(m.pe_count(), 0);
      cycles[700] = 12345;
      j["plural_s"] = m.compute(cycles, "plural").simulated_s;
      j["one_s"] = m.compute_one(700, 12345, "one").simulated_s;
      j["zero_s"] = m.compute_one(5, 0, "zero").simulated_s;
      j["ops"] = m.stats().per_op().at("one").ops;
      bool refused = false;
      try {
        m.compute_one(m.pe_count(), 1);
      } catch (const std::out_of_range&) {
        refused = true;
      }
      j["refused"] = refused;
    });
    EXPECT_GT(out["plural_s"].get<double>(), 0.0);
    EXPECT_EQ(out["one_s"].get<double>(), out["plural_s"].get<double>()); // exact: the same execution
    EXPECT_EQ(out["zero_s"].get<double>(), 0.0);
    EXPECT_EQ(out["ops"].get<uint64_t>(), 1u);
    EXPECT_TRUE(out["refused"].get<bool>());
  }
}

TEST(Stats, CountPerOperationAndInTotal) {
  const json out = json::parse(test::run_isolated([&] {
    Simulation sim(test::source_path("platforms/mp1-1024.xml"));
    json j;
    sim.run([&](Machine& m) {
      std::vector<uint8_t> active(m.pe_count(), 0);
      for (uint32_t p = 0; p < m.pe_count(); p += 2)
        active[p] = 1;
      m.xnet_shift(Dir::E, 3, 4, active, "shift");
      std::vector<RouterRequest> req{{0, 100}, {1, 100}, {2, 100}};
      m.router_send(req, 8, "send");
      const auto& st = m.stats();
      j["shift_msgs"] = st.per_op().at("shift").messages;
      j["shift_hops"] = st.per_op().at("shift").hop_transfers;
      j["send_bytes"] = st.per_op().at("send").bytes;
      j["send_passes"] = st.per_op().at("send").passes;
      j["send_coll"] = st.per_op().at("send").collisions;
      j["total_msgs"] = st.total().messages;
      j["total_ops"] = st.total().ops;
    });
    return j.dump();
  }));
  EXPECT_EQ(out["shift_msgs"], 512);
  EXPECT_EQ(out["shift_hops"], 3 * 512);
  EXPECT_EQ(out["send_bytes"], 24);
  // PEs 0, 1, 2 share cluster 0's channel: three passes, no collision
  // (the channel offers one message per pass).
  EXPECT_EQ(out["send_passes"], 3);
  EXPECT_EQ(out["send_coll"], 0);
  EXPECT_EQ(out["total_msgs"], 515);
  EXPECT_EQ(out["total_ops"], 2);
}

TEST(Platforms, EveryCommittedFileLoadsInSimGrid) {
  for (const char* f : {"mp2-4096", "mp2-16384", "mp1-1024", "mp1-4096", "mp1-16384"}) {
    const json out = json::parse(test::run_isolated([&] {
      Simulation sim(test::source_path(std::string("platforms/") + f + ".xml"));
      json j;
      j["pes"] = sim.machine().pe_count();
      j["xnet_bw"] = sim.machine().xnet_out(0).bandwidth_Bps;
      j["router_lat"] = sim.machine().channel_in(0).latency_s;
      return j.dump();
    }));
    const auto s = PlatformSpec::load(test::source_path(std::string("platforms/") + f + ".xml"));
    EXPECT_EQ(out["pes"], s.integer("pe_count")) << f;
    // SimGrid read the same link values that the spec parsed.
    EXPECT_DOUBLE_EQ(out["xnet_bw"].get<double>(), s.xnet().bw_Bps) << f;
    EXPECT_DOUBLE_EQ(out["router_lat"].get<double>(), s.router().lat_s) << f;
  }
}

namespace {

// A program that meets each of its phases four times: shifts, router sends
// and fetches, plural and one-PE compute, ACU operations. Each operation's
// simulated time, in order, then the machine's phase counts.
json repeated_program(Fidelity f, bool reuse) {
  return json::parse(test::run_isolated([&] {
    Simulation sim(test::source_path("platforms/mp1-1024.xml"));
    json j;
    sim.run([&](Machine& m) {
      m.set_fidelity(f);
      m.set_reuse_timings(reuse);
      const uint32_t P = m.pe_count();
      std::vector<RouterRequest> perm(P);
      for (uint32_t p = 0; p < P; ++p)
        perm[p] = {p, (p * 7 + 3) % P};
      std::vector<uint64_t> cycles(P, 10);
      cycles[P / 3] = 777;
      for (int rep = 0; rep < 4; ++rep) {
        j["ops"].push_back(m.xnet_shift(Dir::E, 2, 16).simulated_s);
        j["ops"].push_back(m.router_send(perm, 8).simulated_s);
        j["ops"].push_back(m.router_fetch(perm, 4).simulated_s);
        j["ops"].push_back(m.compute(cycles).simulated_s);
        j["ops"].push_back(m.compute_one(9, 777).simulated_s); // the plural step's phase
        j["ops"].push_back(m.acu_reduce(1).simulated_s);
        j["ops"].push_back(m.acu_broadcast(3).simulated_s);
        if (rep == 0)
          j["timed_in_round_one"] = m.phases_timed();
      }
      j["now_s"] = m.now_s();
      j["timed"] = m.phases_timed();
      j["reused"] = m.phases_reused();
    });
    sim.run([&](Machine& m) { j["clock_after"] = m.now_s(); }); // SimGrid's clock, settled
    return j.dump();
  }));
}

} // namespace

// docs/model.md ("Timed once"): the fast fidelity times a phase by SimGrid
// the first time and reuses that duration; every operation lasts what it
// lasts with SimGrid timing every phase, and what the reference fidelity
// gives, to rel_tol (the reused duration was measured at another clock
// value: rounding of the event dates only). Only distinct phases are
// timed, and SimGrid's clock is brought to the machine's when the program
// returns.
TEST(TimedOnce, AReusedPhaseLastsWhatSimGridGaveIt) {
  const json reused = repeated_program(Fidelity::fast, true);
  const json every = repeated_program(Fidelity::fast, false);
  const json ref = repeated_program(Fidelity::reference, true);
  ASSERT_EQ(reused["ops"].size(), 28u);
  ASSERT_EQ(every["ops"].size(), 28u);
  ASSERT_EQ(ref["ops"].size(), 28u);
  for (size_t i = 0; i < 28; ++i) {
    const double r = ref["ops"][i];
    EXPECT_GT(r, 0.0) << "operation " << i;
    EXPECT_NEAR(reused["ops"][i].get<double>(), r, rel_tol * r) << "operation " << i;
    EXPECT_NEAR(every["ops"][i].get<double>(), r, rel_tol * r) << "operation " << i;
  }
  const uint64_t all = every["timed"];
  EXPECT_EQ(every["reused"].get<uint64_t>(), 0u);
  EXPECT_EQ(ref["reused"].get<uint64_t>(), 0u); // the reference fidelity times every phase
  EXPECT_EQ(reused["timed"].get<uint64_t>() + reused["reused"].get<uint64_t>(), all);
  // Every distinct phase is met in round one: the three others reuse all.
  // On this homogeneous platform a shift's hops are one phase, a send's
  // passes one or two (a pass whose first circuit ends at its own channel
  // is a phase of its own), a fetch's twice that, and the one-PE step is
  // the plural step's: at most 9 phases timed.
  EXPECT_EQ(reused["timed"].get<uint64_t>(), reused["timed_in_round_one"].get<uint64_t>());
  EXPECT_LE(reused["timed"].get<uint64_t>(), 9u);
  EXPECT_GT(all, 4 * 9u);
  const double end = every["now_s"];
  EXPECT_NEAR(reused["now_s"].get<double>(), end, rel_tol * end);
  EXPECT_NEAR(reused["clock_after"].get<double>(), reused["now_s"].get<double>(), rel_tol * end);
}
