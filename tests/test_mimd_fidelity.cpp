// The MIMD fast fidelity (model/mimd_machine.hpp; docs/model.md, "MIMD
// fidelities") against the reference: a message alone takes exactly what
// one SimGrid communication takes; messages sharing a link take as long
// together; frames on the torus, the fat tree and the dragonfly agree
// within 1 % on every frame and set-up time with every count equal; the
// attribution's parts still sum to the frame and the set-up.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <simgrid/s4u/Engine.hpp>

#include "harness.hpp"
#include "mimd_frames.hpp"
#include "mimd_machine.hpp"
#include "render.hpp"
#include "simulation.hpp"

using namespace pwsim;
using nlohmann::json;

namespace {

SimulationOptions with(Fidelity f) {
  SimulationOptions so;
  so.mimd_fidelity = f;
  return so;
}

// Every PE puts `bytes` to dst[pe] at once (none where dst[pe] == pe),
// receives what comes, waits for its puts: when each PE's sends were done
// and when it had received everything, and the last PE's finish.
json pattern(const std::string& platform, Fidelity f, const std::vector<uint32_t>& dst, uint64_t bytes) {
  return json::parse(test::run_isolated([&] {
    Simulation sim(test::source_path(platform), with(f));
    MimdMachine& mm = sim.mimd_machine();
    mm.set_mailboxes({"in"});
    std::vector<uint32_t> incoming(mm.pe_count(), 0);
    for (uint32_t p = 0; p < dst.size(); ++p)
      if (dst[p] != p)
        ++incoming[dst[p]];
    json sent = json::array(), got = json::array();
    for (uint32_t p = 0; p < mm.pe_count(); ++p) {
      sent.push_back(0.0);
      got.push_back(0.0);
    }
    sim.run_mimd([&](MimdMachine& m, uint32_t pe) {
      PendingSends s;
      if (pe < dst.size() && dst[pe] != pe)
        m.put(pe, dst[pe], 0, std::make_unique<Packet>(), bytes, "t", s);
      for (uint32_t k = 0; k < incoming[pe]; ++k)
        m.get(pe, 0);
      got[pe] = m.now_s();
      m.wait_sends(pe, s);
      sent[pe] = m.now_s();
    });
    double end = 0;
    for (const auto& s : mm.pe_stats())
      end = std::max(end, s.finish_s);
    return json{{"sent", sent}, {"got", got}, {"end", end}}.dump();
  }));
}

// Frames of `variants` on `platform` with fidelity f, one child process.
json frames(const std::string& platform, Fidelity f, const std::string& volume, const std::vector<std::string>& variants,
            double threshold) {
  return test::mimd_frames(platform, f, volume, variants, threshold);
}

double sum3(const json& k) {
  return k["compute"].get<double>() + k["communication"].get<double>() + k["synchronisation"].get<double>();
}

} // namespace

// Alone on its route, a put takes latency + bytes / narrowest bandwidth in
// both (CM02, factors 1): the fast fidelity's queues are empty, so its time
// is that closed form, and SimGrid's is too (to its clock's rounding, 1e-12
// relative here).
TEST(MimdFidelity, AMessageAloneTakesWhatSimGridGivesIt) {
  for (const char* platform : {"platforms/t3d-16.xml", "platforms/cs2-256.xml", "platforms/dragonfly-16.xml"}) {
    std::vector<uint32_t> dst = {5};
    const json ref = pattern(platform, Fidelity::reference, dst, 3'000'000);
    const json fast = pattern(platform, Fidelity::fast, dst, 3'000'000);
    const double r = ref["sent"][0].get<double>(), f = fast["sent"][0].get<double>();
    EXPECT_GT(r, 0.0) << platform;
    EXPECT_NEAR(f, r, 1e-12 * r) << platform;
    EXPECT_NEAR(fast["got"][5].get<double>(), ref["got"][5].get<double>(), 1e-12 * r) << platform;
  }
}

// Two PEs of one node put to the same far PE: their messages share every
// link of the route. Max-min gives each half the bandwidth, and so do the
// fast fidelity's links: both end at 2 x bytes / bw, 1e-12 relative.
TEST(MimdFidelity, MessagesSharingALinkEndTogether) {
  const std::vector<uint32_t> dst = {8, 8, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
  const json ref = pattern("platforms/t3d-16.xml", Fidelity::reference, dst, 3'000'000);
  const json fast = pattern("platforms/t3d-16.xml", Fidelity::fast, dst, 3'000'000);
  const double r = ref["got"][8].get<double>();
  EXPECT_NEAR(fast["got"][8].get<double>(), r, 1e-12 * r);
  EXPECT_NEAR(fast["end"].get<double>(), ref["end"].get<double>(), 1e-12 * r);
  for (int pe : {0, 1})
    EXPECT_NEAR(fast["sent"][pe].get<double>(), ref["sent"][pe].get<double>(), 1e-12 * r) << pe;
}

// The netbench patterns (every PE at once) on the shipped 256-PE files:
// the last message's arrival within 1 %.
TEST(MimdFidelity, EveryPeAtOnceEndsWithinOnePercent) {
  for (const char* platform : {"platforms/t3d-256.xml", "platforms/cs2-256.xml", "platforms/dragonfly-256.xml"}) {
    std::vector<uint32_t> half(256), shift(256);
    for (uint32_t p = 0; p < 256; ++p) {
      half[p] = (p + 128) % 256;
      shift[p] = (p + 1) % 256;
    }
    for (const auto* d : {&half, &shift}) {
      const double r = pattern(platform, Fidelity::reference, *d, 65536)["end"].get<double>();
      const double f = pattern(platform, Fidelity::fast, *d, 65536)["end"].get<double>();
      EXPECT_NEAR(f, r, 0.01 * r) << platform << (d == &half ? " half" : " shift-1");
    }
  }
}

// Frames: every frame and set-up time within 1 % (the tolerance the fast
// fidelity is held to), the counts equal, and the attribution's parts sum
// to the frame and the set-up (1e-12 relative, as test_attribution's) in
// the fast fidelity. Dynamic balancing: who steals what follows the clock,
// and a small change in it changes the steals: its times are not compared,
// its parts must still sum. With static balancing the order in which a
// PE's received nodes arrive orders its work list and so its buffers'
// flushes: the network's messages and bytes of the timed variants are held
// within 1 %, the records, the nodes and the balancing exactly.
TEST(MimdFidelity, FramesAgreeWithinOnePercentAndCountAlike) {
  struct Case {
    const char* platform;
    const char* volume;
    double threshold;
  };
  const std::vector<std::string> variants = {"0", "5", "dynamic"};
  const auto within = [](const json& f, const json& r, double rel) {
    return std::fabs(f.get<double>() - r.get<double>()) <= rel * r.get<double>();
  };
  for (const Case& c : {Case{"platforms/t3d-16.xml", "box64", 0}, Case{"platforms/t3d-256.xml", "brain64", 97},
                        Case{"platforms/cs2-256.xml", "box64", 0}, Case{"platforms/cs2-256.xml", "brain64", 97},
                        Case{"platforms/dragonfly-16.xml", "brain64", 97},
                        Case{"platforms/dragonfly-256.xml", "box64", 0}}) {
    const json ref = frames(c.platform, Fidelity::reference, c.volume, variants, c.threshold);
    const json fast = frames(c.platform, Fidelity::fast, c.volume, variants, c.threshold);
    ASSERT_EQ(ref.size(), variants.size());
    ASSERT_EQ(fast.size(), variants.size());
    for (size_t i = 0; i < variants.size(); ++i) {
      const std::string what = std::string(c.platform) + " " + c.volume + " variant " + variants[i];
      const json &r = ref[i], &f = fast[i];
      EXPECT_EQ(f["fidelity"], "mimd fast (one actor per PE, links shared by their messages)") << what;
      EXPECT_EQ(r["fidelity"], "mimd (one actor per PE)") << what;
      for (const char* t : {"rotation", "compositing", "total", "preprocessing", "load_balancing"}) {
        if (variants[i] == "dynamic")
          break;
        const double rv = r["time_s"][t].get<double>(), fv = f["time_s"][t].get<double>();
        EXPECT_NEAR(fv, rv, 0.01 * rv) << what << " " << t;
      }
      const bool timed_counts = variants[i] != "0";
      for (const char* n : {"messages", "bytes"}) {
        if (timed_counts)
          EXPECT_TRUE(within(f["network"][n], r["network"][n], 0.01)) << what << " " << n;
        else
          EXPECT_EQ(f["network"][n], r["network"][n]) << what << " " << n;
      }
      EXPECT_EQ(f["network"]["sample_records"], r["network"]["sample_records"]) << what;
      EXPECT_EQ(f["nodes"]["total"], r["nodes"]["total"]) << what;
      if (variants[i] != "dynamic") {
        EXPECT_EQ(f["nodes"]["max_per_pe"], r["nodes"]["max_per_pe"]) << what;
        for (const char* n : {"bytes", "nodes_moved", "transfers", "steals"})
          EXPECT_EQ(f["load_balancing"][n], r["load_balancing"][n]) << what << " " << n;
      }
      const json& t = f["time_s"];
      const double frame = t["total"].get<double>();
      const double setup = t["preprocessing"].get<double>() + t["load_balancing"].get<double>();
      EXPECT_NEAR(sum3(t["frame_by_kind"]), frame, 1e-12 * frame) << what;
      EXPECT_NEAR(sum3(t["setup_by_kind"]), setup, 1e-12 * setup) << what;
      for (const char* part : {"compute", "communication", "synchronisation", "contention", "imbalance"})
        EXPECT_GE(t["frame_by_kind"][part].get<double>(), 0.0) << what << " " << part;
      EXPECT_LE(t["frame_by_kind"]["contention"].get<double>(),
                t["frame_by_kind"]["communication"].get<double>() * (1 + 1e-12))
          << what;
    }
  }
}

// A mailbox hands its packets over in the order the reference's SimGrid
// mailbox (a permanent receiver) does, in both fidelities: a big message
// put first from far, a small one put a little later from the same node.
TEST(MimdFidelity, AMailboxHandsPacketsOverAsSimGridDoes) {
  const auto order = [](Fidelity f) {
    return json::parse(test::run_isolated([f] {
      Simulation sim(test::source_path("platforms/t3d-16.xml"), with(f));
      sim.mimd_machine().set_mailboxes({"in"});
      json got = json::array();
      sim.run_mimd([&](MimdMachine& m, uint32_t pe) {
        PendingSends s;
        if (pe == 0)
          m.put(0, 9, 0, std::make_unique<Packet>(), 3'000'000, "big", s);
        if (pe == 8) {
          m.compute(8, 10, "later");
          m.put(8, 9, 0, std::make_unique<Packet>(), 8, "small", s);
        }
        if (pe == 9)
          for (int k = 0; k < 2; ++k) {
            const auto p = m.get(9, 0);
            got.push_back({{"src", p->src}, {"at", m.now_s()}});
          }
        m.wait_sends(pe, s);
      });
      return got.dump();
    }));
  };
  const json ref = order(Fidelity::reference), fast = order(Fidelity::fast);
  ASSERT_EQ(ref.size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(fast[k]["src"], ref[k]["src"]) << k;
    EXPECT_NEAR(fast[k]["at"].get<double>(), ref[k]["at"].get<double>(), 1e-12) << k;
  }
  std::printf("reference order: %s\n", ref.dump().c_str());
}

// Deferred compute (MimdMachine::defer_compute, the fast fidelity): PE 0
// computes three runs (1000, 2000 and 3000 cycles) and puts after each to
// PE 1, which receives them; PE 1 computes 500 cycles before each get. Each
// PE's clock inside a run is its work so far (cycles over the 150 MHz core,
// to 1e-15 s: the sum's rounding), the times PE 1 receives at are the
// reference's (to 1e-12 s, SimGrid's clock), and the compute's totals equal.
// Off (the default), and under the reference, the same times from
// SimGrid's own executions; deferred, SimGrid's clock stays behind the
// PE's by its run's work until the put.
TEST(MimdFidelity, DeferredComputeKeepsEveryTime) {
  const auto run = [](Fidelity f, bool defer) {
    return json::parse(test::run_isolated([&] {
      Simulation sim(test::source_path("platforms/t3d-16.xml"), with(f));
      MimdMachine& mm = sim.mimd_machine();
      mm.set_mailboxes({"in"});
      json out = {{"inside", json::array()}, {"ahead", json::array()}, {"got", json::array()}};
      sim.run_mimd([&](MimdMachine& m, uint32_t pe) {
        m.defer_compute(pe, defer);
        if (pe == 0) {
          PendingSends s;
          for (uint64_t c : {1000, 2000, 3000}) {
            const double t0 = m.now_s(pe);
            m.compute(pe, c, "work");
            out["inside"].push_back(m.now_s() - t0); // the actor's own clock
            out["ahead"].push_back(m.now_s(pe) - simgrid::s4u::Engine::get_clock()); // not yet SimGrid's
            m.put(pe, 1, 0, std::make_unique<Packet>(), 64, "t", s);
          }
          m.wait_sends(pe, s);
        } else if (pe == 1) {
          for (int k = 0; k < 3; ++k) {
            m.compute(pe, 500, "work");
            m.get(pe, 0);
            out["got"].push_back(m.now_s(pe));
          }
        }
      });
      out["compute_s"] = mm.pe_stats()[0].compute_s + mm.pe_stats()[1].compute_s;
      out["end"] = std::max(mm.pe_stats()[0].finish_s, mm.pe_stats()[1].finish_s);
      return out.dump();
    }));
  };
  const json ref = run(Fidelity::reference, true), fast = run(Fidelity::fast, true), plain = run(Fidelity::fast, false);
  const double hz = 150e6; // t3d-16's clock_hz
  ASSERT_EQ(fast["inside"].size(), 3u);
  const uint64_t cycles[] = {1000, 2000, 3000};
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(fast["inside"][i].get<double>(), cycles[i] / hz, 1e-15) << i;
    EXPECT_NEAR(fast["ahead"][i].get<double>(), cycles[i] / hz, 1e-15) << i; // one sleep, at the put
    EXPECT_EQ(ref["ahead"][i].get<double>(), 0.0) << i;
    EXPECT_EQ(plain["ahead"][i].get<double>(), 0.0) << i;
    EXPECT_NEAR(ref["inside"][i].get<double>(), cycles[i] / hz, 1e-12) << i;
    EXPECT_NEAR(fast["got"][i].get<double>(), ref["got"][i].get<double>(), 1e-12) << i;
    EXPECT_NEAR(plain["inside"][i].get<double>(), cycles[i] / hz, 1e-12) << i;
    EXPECT_NEAR(plain["got"][i].get<double>(), ref["got"][i].get<double>(), 1e-12) << i;
  }
  EXPECT_NEAR(fast["compute_s"].get<double>(), ref["compute_s"].get<double>(), 1e-12);
  EXPECT_NEAR(fast["end"].get<double>(), ref["end"].get<double>(), 1e-12);
  EXPECT_GT(fast["got"][2].get<double>(), 6000 / hz); // it waited for PE 0's work
}
