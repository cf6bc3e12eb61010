// Every simulated second attributed (model/attribution.hpp; docs/model.md,
// "Where the time goes"): the frame's and the set-up's parts sum to them
// for every variant on both families, and an ablation (--ideal) removes
// exactly the part it names on the SIMD machine.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "harness.hpp"
#include "mimd_frames.hpp"
#include "mimd_machine.hpp"
#include "render.hpp"
#include "router_schedule.hpp"
#include "variants.hpp"

using namespace pwsim;
using nlohmann::json;

namespace {

// The frames of `variants` on `platform`, each with `ideal` free, rendered
// in one child process: their reports in order.
json reports(const std::string& platform, const std::string& volume, const std::vector<std::string>& variants,
             IdealParts ideal = {}, double threshold = 0) {
  return test::frame_reports(platform, volume, variants, threshold, {}, ideal);
}

std::vector<std::string> variants_for(bool mimd) {
  std::vector<std::string> names;
  for (const VariantInfo& v : variant_registry())
    if (mimd ? v.mimd != nullptr : v.simd != nullptr)
      names.push_back(v.name);
  return names;
}

double sum3(const json& k) {
  return k["compute"].get<double>() + k["communication"].get<double>() + k["synchronisation"].get<double>();
}

// The parts sum to the whole to 1e-12 relative: each part is a compensated
// sum of the operations' times, the whole the clock's advance (they differ
// by the clock's rounding at its magnitude, far below 1e-12 of a frame).
void expect_partition(const json& r, const std::string& what) {
  const json& t = r["time_s"];
  const double frame = t["total"].get<double>();
  const double setup = t["preprocessing"].get<double>() + t["load_balancing"].get<double>();
  const json& f = t["frame_by_kind"];
  const json& s = t["setup_by_kind"];
  EXPECT_NEAR(sum3(f), frame, 1e-12 * frame) << what;
  EXPECT_NEAR(sum3(s), setup, 1e-12 * std::max(setup, 1e-30)) << what;
  for (const json* k : {&f, &s}) {
    for (const char* part : {"compute", "communication", "synchronisation", "contention", "imbalance"})
      EXPECT_GE((*k)[part].get<double>(), 0.0) << what << " " << part;
    EXPECT_LE((*k)["contention"].get<double>(), (*k)["communication"].get<double>() * (1 + 1e-12)) << what;
    EXPECT_LE((*k)["imbalance"].get<double>(), sum3(*k) * (1 + 1e-12)) << what;
  }
}

} // namespace

TEST(Attribution, EverySimdVariantsPartsSumToItsFrameAndSetUp) {
  const auto names = variants_for(false);
  const json rs = reports("platforms/mp2-4096.xml", "box64", names);
  ASSERT_EQ(rs.size(), names.size());
  for (size_t i = 0; i < names.size(); ++i)
    expect_partition(rs[i], "SIMD variant " + names[i]);
}

TEST(Attribution, EveryMimdVariantsPartsSumToItsFrameAndSetUp) {
  for (const char* platform : {"platforms/t3d-16.xml", "platforms/dragonfly-16.xml"}) {
    const auto names = variants_for(true);
    const json rs = reports(platform, "brain64", names, {}, 97);
    ASSERT_EQ(rs.size(), names.size());
    for (size_t i = 0; i < names.size(); ++i) {
      expect_partition(rs[i], std::string(platform) + " variant " + names[i]);
      const json& b = rs[i]["time_s"]["frame_by_kind_busiest_pe"];
      // The busiest PE's split is one PE's window: its parts sum to the frame too.
      EXPECT_NEAR(sum3(b), rs[i]["time_s"]["total"].get<double>(), 1e-12 * rs[i]["time_s"]["total"].get<double>());
      EXPECT_GE(b["compute"].get<double>() + b["communication"].get<double>(),
                rs[i]["time_s"]["frame_by_kind"]["compute"].get<double>() +
                    rs[i]["time_s"]["frame_by_kind"]["communication"].get<double>() - 1e-15);
    }
  }
}

// SIMD operations run one after another on an empty network and idle PEs:
// making one part free takes exactly its time out of the frame (1e-9
// relative: the clock's rounding over a different sequence of phases).
TEST(Attribution, SimdAblationRemovesExactlyThatPart) {
  const std::vector<std::string> names{"0", "5", "dynamic", "precomposite", "precomposite-5"};
  const json base = reports("platforms/mp2-4096.xml", "box64", names);
  const std::vector<std::pair<IdealParts, const char*>> parts{
      {{true, false, false}, "communication"}, {{false, true, false}, "compute"}, {{false, false, true}, "synchronisation"}};
  for (const auto& [ideal, kind] : parts) {
    const json free = reports("platforms/mp2-4096.xml", "box64", names, ideal);
    for (size_t i = 0; i < names.size(); ++i) {
      const double frame = base[i]["time_s"]["total"].get<double>();
      const double expected = frame - base[i]["time_s"]["frame_by_kind"][kind].get<double>();
      EXPECT_NEAR(free[i]["time_s"]["total"].get<double>(), expected, 1e-9 * frame) << names[i] << " " << kind;
      EXPECT_TRUE(free[i].contains("ideal")) << names[i];
      // Counted as before: the same messages and collisions.
      EXPECT_EQ(free[i]["router"]["messages"], base[i]["router"]["messages"]) << names[i];
      EXPECT_EQ(free[i]["router"]["collisions"], base[i]["router"]["collisions"]) << names[i];
    }
  }
}

// composite_tree is the tree's router sends and its PEs' combining: each
// unit's part is its own, and with the network free only the combining is left.
TEST(Attribution, CompositingTreeSplitsIntoRouterAndPeArray) {
  const json r = reports("platforms/mp2-4096.xml", "box64", {"5"})[0];
  const json& op = r["operations"]["composite_tree"];
  EXPECT_EQ(op["unit"], "pe_array+router");
  const double router = op["simulated_s_by_unit"]["router"].get<double>();
  const double pe = op["simulated_s_by_unit"]["pe_array"].get<double>();
  EXPECT_GT(router, 0);
  EXPECT_GT(pe, 0);
  EXPECT_NEAR(router + pe, op["simulated_s"].get<double>(), 1e-12 * op["simulated_s"].get<double>());
  const json free = reports("platforms/mp2-4096.xml", "box64", {"5"}, {true, false, false})[0];
  EXPECT_NEAR(free["operations"]["composite_tree"]["simulated_s"].get<double>(), pe, 1e-9 * pe);
}

// Pre-compositing's segment sends are router operations: communication, and
// in the congestion of every router operation.
TEST(Attribution, SegmentSendsAreCommunicationAndInTheCongestion) {
  const json r = reports("platforms/mp2-4096.xml", "box64", {"precomposite-5"})[0];
  const json& seg = r["operations"]["segment_send"];
  EXPECT_EQ(seg["unit"], "router");
  EXPECT_GT(seg["collisions"].get<uint64_t>(), 0u);
  double router_s = 0;
  for (const auto& [label, op] : r["operations"].items())
    if (op["simulated_s_by_unit"].contains("router"))
      router_s += op["simulated_s_by_unit"]["router"].get<double>();
  double xnet_s = 0;
  for (const auto& [label, op] : r["operations"].items())
    if (op["simulated_s_by_unit"].contains("xnet"))
      xnet_s += op["simulated_s_by_unit"]["xnet"].get<double>();
  const json& t = r["time_s"];
  // Every router and X-net second of the run is communication, in the frame or the set-up.
  EXPECT_NEAR(router_s + xnet_s,
              t["frame_by_kind"]["communication"].get<double>() + t["setup_by_kind"]["communication"].get<double>(),
              1e-12 * (router_s + xnet_s));
  EXPECT_GE(r["router"]["conflict_free_passes"].get<uint64_t>(), seg["conflict_free_passes"].get<uint64_t>());
  const double congestion = double(r["router"]["passes"].get<uint64_t>()) /
                                double(r["router"]["conflict_free_passes"].get<uint64_t>()) - 1.0;
  EXPECT_DOUBLE_EQ(r["router"]["congestion_every_operation"].get<double>(), congestion);
}

// On a MIMD machine the PEs overlap their parts: a free network shortens the
// frame, and no ablation lengthens it.
TEST(Attribution, MimdAblationShortensTheFrame) {
  const std::vector<std::string> names{"0", "dynamic"};
  const json base = reports("platforms/t3d-16.xml", "brain64", names, {}, 97);
  for (const IdealParts ideal : {IdealParts{true, false, false}, IdealParts{false, true, false}, IdealParts{false, false, true}}) {
    const json free = reports("platforms/t3d-16.xml", "brain64", names, ideal, 97);
    for (size_t i = 0; i < names.size(); ++i) {
      EXPECT_LE(free[i]["time_s"]["total"].get<double>(), base[i]["time_s"]["total"].get<double>() * (1 + 1e-9))
          << names[i];
      if (names[i] == "0") { // work stealing's messages follow the timing; variant 0's do not
        EXPECT_EQ(free[i]["network"]["messages"], base[i]["network"]["messages"]) << names[i];
      }
    }
  }
  const json net = reports("platforms/t3d-16.xml", "brain64", names, {true, false, false}, 97);
  for (size_t i = 0; i < names.size(); ++i)
    EXPECT_LT(net[i]["time_s"]["total"].get<double>(), base[i]["time_s"]["total"].get<double>()) << names[i];
}

// Closed forms on the machines themselves: each operation's time goes to
// its unit's kind, a compute step's idle PEs to imbalance, a router
// operation's passes beyond the conflict-free schedule's to contention.
TEST(AttributionClosedForm, SimdOperationsGoToTheirKinds) {
  const json j = json::parse(test::run_isolated([] {
    Simulation sim(test::source_path("platforms/mp1-1024.xml"));
    json out;
    sim.run([&](Machine& m) {
      m.set_phase("x");
      std::vector<uint64_t> cycles(m.pe_count(), 10);
      cycles[517] = 1000; // the slowest PE
      cycles[3] = 0;      // disabled
      const double step = m.compute(cycles).simulated_s;
      // A random permutation (fixed seed): collisions beyond the conflict-free passes.
      std::vector<RouterRequest> req(m.pe_count());
      std::vector<uint32_t> dst(m.pe_count());
      for (uint32_t p = 0; p < dst.size(); ++p)
        dst[p] = p;
      uint64_t state = 12345;
      for (uint32_t p = static_cast<uint32_t>(dst.size()) - 1; p > 0; --p) {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        std::swap(dst[p], dst[(state >> 33) % (p + 1)]);
      }
      for (uint32_t p = 0; p < dst.size(); ++p)
        req[p] = {p, dst[p]};
      const OpCounters send = m.router_send(req, 4);
      const uint64_t least = conflict_free_passes(m.clusters(), req);
      const double shift = m.xnet_shift(Dir::E, 2, 4).simulated_s;
      const double reduce = m.acu_reduce(1).simulated_s;
      const TimeByKind k = m.time_by_kind({"x"});
      out = {{"step", step},           {"send", send.simulated_s}, {"passes", send.passes}, {"least", least},
             {"shift", shift},         {"reduce", reduce},         {"compute", k.compute},
             {"communication", k.communication}, {"synchronisation", k.synchronisation},
             {"contention", k.contention}, {"imbalance", k.imbalance}, {"time_in", m.time_in({"x"})}};
    });
    return out.dump();
  }));
  const double step = j["step"], send = j["send"], shift = j["shift"], reduce = j["reduce"];
  const double passes = j["passes"].get<double>(), least = j["least"].get<double>();
  ASSERT_GT(passes, least) << "the permutation should collide";
  EXPECT_DOUBLE_EQ(j["compute"].get<double>(), step);
  EXPECT_NEAR(j["communication"].get<double>(), send + shift, 1e-15 * (send + shift));
  EXPECT_DOUBLE_EQ(j["synchronisation"].get<double>(), reduce);
  EXPECT_NEAR(j["contention"].get<double>(), send * (passes - least) / passes, 1e-15 * send);
  // 1022 PEs at 10 cycles, one at 1000, one disabled, of 1024: idle share 1 - mean / slowest.
  const double idle = 1.0 - (1022 * 10.0 + 1000.0) / (1024 * 1000.0);
  EXPECT_NEAR(j["imbalance"].get<double>(), step * idle, 1e-12 * step);
  EXPECT_NEAR(j["time_in"].get<double>(), step + send + shift + reduce, 1e-15 * j["time_in"].get<double>());
}

TEST(AttributionClosedForm, MimdStartUpAndWaitingAreCommunication) {
  const json j = json::parse(test::run_isolated([] {
    Simulation sim(test::source_path("platforms/t3d-16.xml"));
    MimdMachine& mm = sim.mimd_machine();
    mm.set_mailboxes({"in"});
    json out;
    sim.run_mimd([&](MimdMachine& m, uint32_t pe) {
      m.set_phase(pe, "x");
      if (pe == 0) {
        m.compute(0, 1000, "work");
        PendingSends s;
        m.put(0, 2, 0, std::make_unique<Packet>(), 300'000, "t", s);
        m.wait_sends(0, s);
        out["sent_at"] = m.now_s();
      }
      if (pe == 2) {
        m.get(2, 0);
        out["got_at"] = m.now_s();
      }
    });
    for (uint32_t pe : {0u, 2u}) {
      const MimdPeTime t = mm.pe_time(pe, {"x"});
      out[std::to_string(pe)] = {{"work", t.work}, {"communication", t.communication}, {"barrier", t.barrier}};
    }
    out["clock"] = mm.clock_hz();
    return out.dump();
  }));
  const double clock = j["clock"];
  EXPECT_NEAR(j["0"]["work"].get<double>(), 1000 / clock, 1e-12);
  // PE 0: the start-up and the wait for its put, up to its send's end.
  EXPECT_NEAR(j["0"]["communication"].get<double>(), j["sent_at"].get<double>() - 1000 / clock, 1e-15);
  // PE 2: waiting for the message, all of its time until it arrived.
  EXPECT_NEAR(j["2"]["communication"].get<double>(), j["got_at"].get<double>(), 1e-15);
  EXPECT_EQ(j["2"]["work"].get<double>(), 0.0);
}
