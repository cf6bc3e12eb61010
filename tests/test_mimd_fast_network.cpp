// The MIMD fast fidelity's network (model/fast_network.hpp) on its own, and
// frames with it against the reference (one SimGrid communication per
// message) on small machines of every MIMD family.
//
// The machines of 16 and 64 PEs not shipped in platforms/ are in
// tests/mimd_platforms/, written by `platforms/gen_platforms.py machine
// --base B --set ...` as experiments/bench/bench_mimd_scale.py writes them
// (torus-64: t3d-256 with torus_dims=4,4,2; fat-tree-16 and -64: cs2-256
// with 4-ary fat_tree_parameters of 2 and 3 levels; dragonfly-64:
// dragonfly-256 with dragonfly_parameters=2,1;2,1;4,1;4).
#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fast_network.hpp"
#include "mimd_frames.hpp"

using namespace pwsim;
using nlohmann::json;

namespace {

// Runs `net` until nothing is left; each flow's end.
std::vector<double> ends(FastNetwork& net) {
  std::vector<double> at(net.flow_count(), -1);
  for (double t = net.next_event(); t < FastNetwork::never; t = net.next_event())
    net.advance_to(t, [&](uint32_t f, double when) { at[f] = when; });
  return at;
}

} // namespace

// Max-min, not each link on its own: flow 1 on link A, flow 2 on A and B,
// flows 3 and 4 on B (capacity 1, penalty 1, 1 byte each). B gives 2, 3, 4
// a third each; A then gives flow 1 the two thirds flow 2 leaves (a link's
// own fair share would give it a half). Flow 1 ends at 1.5; the others at
// 3 (B's share does not change when flow 1 ends). Exact in binary floating
// point to rounding: 1e-12.
TEST(FastNetwork, SharesByMaxMinNotLinkByLink) {
  FastNetwork net;
  const uint32_t a = net.add_link(1), b = net.add_link(1);
  net.add_flow(0, {a}, 1, 10, 1);
  net.add_flow(0, {a, b}, 1, 10, 1);
  net.add_flow(0, {b}, 1, 10, 1);
  net.add_flow(0, {b}, 1, 10, 1);
  const std::vector<double> at = ends(net);
  EXPECT_NEAR(at[0], 1.5, 1e-12);
  for (int f : {1, 2, 3})
    EXPECT_NEAR(at[f], 3.0, 1e-12) << f;
}

// CM02's weights: on one link of capacity 3, a flow of penalty 1 and one
// of penalty 2 run at 2 and 1 (rate = lambda / penalty); with 2 bytes
// each, the first ends at 1, the second then alone at 3 B/s, at 1 + 1/3.
// A flow's bound holds it below its share: bound 1 on a link of 4 with a
// second flow leaves that one 3. And a flow joins at its join time.
TEST(FastNetwork, PenaltiesBoundsAndJoins) {
  {
    FastNetwork net;
    const uint32_t l = net.add_link(3);
    net.add_flow(0, {l}, 1, 10, 2);
    net.add_flow(0, {l}, 2, 10, 2);
    const std::vector<double> at = ends(net);
    EXPECT_NEAR(at[0], 1.0, 1e-12);
    EXPECT_NEAR(at[1], 1.0 + 1.0 / 3, 1e-12);
  }
  {
    FastNetwork net;
    const uint32_t l = net.add_link(4);
    net.add_flow(0, {l}, 1, 1, 1);
    net.add_flow(0, {l}, 1, 10, 3);
    const std::vector<double> at = ends(net);
    EXPECT_NEAR(at[0], 1.0, 1e-12);
    EXPECT_NEAR(at[1], 1.0, 1e-12);
  }
  {
    FastNetwork net;
    const uint32_t l = net.add_link(2);
    net.add_flow(0, {l}, 1, 10, 2);   // alone at 2 until 0.5, then at 1
    net.add_flow(0.5, {l}, 1, 10, 1); // from 0.5 at 1: ends at 1.5
    const std::vector<double> at = ends(net);
    EXPECT_NEAR(at[0], 1.5, 1e-12);
    EXPECT_NEAR(at[1], 1.5, 1e-12);
  }
}

// A re-solve keeps the flows below the level it touches as they are, and
// their bandwidth used: flow h on links A (capacity 1) and B (capacity 2)
// and flow a on A run at 0.5 (A's share); g joining B at 0.1 gets what h
// leaves of B, 1.5, and its 1.5 bytes end at 1.1; h and a (1 byte) at 2.
TEST(FastNetwork, ARejoinKeepsLowerFlowsAndTheirBandwidth) {
  FastNetwork net;
  const uint32_t a = net.add_link(1), b = net.add_link(2);
  net.add_flow(0, {a, b}, 1, 10, 1);
  net.add_flow(0, {a}, 1, 10, 1);
  net.add_flow(0.1, {b}, 1, 10, 1.5);
  const std::vector<double> at = ends(net);
  EXPECT_NEAR(at[0], 2.0, 1e-12);
  EXPECT_NEAR(at[1], 2.0, 1e-12);
  EXPECT_NEAR(at[2], 1.1, 1e-12);
}

// The weighted max-min rates of `flows` (routes over links of `capacity`,
// penalties, bounds), by plain progressive filling over every link: the
// re-solves' rates must be these.
static std::vector<double> max_min(const std::vector<double>& capacity, const std::vector<std::vector<uint32_t>>& route,
                             const std::vector<double>& penalty, const std::vector<double>& bound,
                             const std::vector<bool>& on) {
  const size_t n = route.size();
  std::vector<double> rate(n, -1);
  for (size_t f = 0; f < n; ++f)
    if (!on[f])
      rate[f] = 0;
  for (;;) {
    double lambda = FastNetwork::never;
    for (size_t f = 0; f < n; ++f)
      if (rate[f] < 0)
        lambda = std::min(lambda, bound[f] * penalty[f]);
    if (lambda == FastNetwork::never)
      break; // every flow fixed
    for (size_t l = 0; l < capacity.size(); ++l) {
      double left = capacity[l], weights = 0;
      for (size_t f = 0; f < n; ++f)
        if (on[f] && std::find(route[f].begin(), route[f].end(), l) != route[f].end())
          (rate[f] < 0 ? weights : left) += rate[f] < 0 ? 1 / penalty[f] : -rate[f];
      if (weights > 0)
        lambda = std::min(lambda, std::max(0.0, left) / weights);
    }
    // Fix the flows of the links that fill at lambda, and those bounded there.
    std::vector<size_t> fixing;
    for (size_t f = 0; f < n; ++f) {
      if (rate[f] >= 0)
        continue;
      bool fixed = bound[f] * penalty[f] <= lambda * (1 + 1e-12);
      for (const uint32_t l : route[f]) {
        double left = capacity[l], weights = 0;
        for (size_t o = 0; o < n; ++o)
          if (on[o] && std::find(route[o].begin(), route[o].end(), l) != route[o].end())
            (rate[o] < 0 ? weights : left) += rate[o] < 0 ? 1 / penalty[o] : -rate[o];
        fixed = fixed || std::max(0.0, left) / weights <= lambda * (1 + 1e-12);
      }
      if (fixed)
        fixing.push_back(f);
    }
    for (const size_t f : fixing)
      rate[f] = std::min(bound[f], lambda / penalty[f]);
  }
  return rate;
}

// The re-solves follow only the links whose filling can change: on random
// flow sets (random routes over a few shared links, penalties, bounds,
// joins and sizes, so that joins and ends come at every level), after every
// event every active flow's rate equals plain progressive filling's over
// all the flows within 1e-9 relative (rounding in sums of tens of rates,
// and the 1e-12 within which a re-solve keeps a rate as it was).
TEST(FastNetwork, IncrementalRatesEqualAWholeSolve) {
  std::mt19937 random(12345);
  std::uniform_real_distribution<double> unit(0, 1);
  int checks = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const size_t links = 3 + trial % 8, flows = 10 + 3 * trial;
    FastNetwork net;
    std::vector<double> capacity(links);
    for (size_t l = 0; l < links; ++l)
      capacity[l] = 1 + 3 * unit(random);
    for (const double c : capacity)
      net.add_link(c);
    std::vector<std::vector<uint32_t>> route(flows);
    std::vector<double> penalty(flows), bound(flows), join(flows);
    for (size_t f = 0; f < flows; ++f) {
      const size_t hops = 1 + random() % std::min<size_t>(4, links);
      while (route[f].size() < hops) {
        const auto l = static_cast<uint32_t>(random() % links);
        if (std::find(route[f].begin(), route[f].end(), l) == route[f].end())
          route[f].push_back(l);
      }
      // A few penalties and bounds alike, so that levels tie as on a torus.
      penalty[f] = trial % 3 == 0 ? 1 + random() % 2 : 0.5 + 2 * unit(random);
      bound[f] = random() % 3 == 0 ? 0.2 + unit(random) : 10;
      join[f] = random() % 2 == 0 ? 0 : 5 * unit(random);
      net.add_flow(join[f], route[f], penalty[f], bound[f], 0.1 + 3 * unit(random));
    }
    for (double t = net.next_event(); t < FastNetwork::never; t = net.next_event()) {
      net.advance_to(t, [](uint32_t, double) {});
      std::vector<bool> on(flows);
      for (size_t f = 0; f < flows; ++f)
        on[f] = join[f] <= net.clock() && !net.ended(static_cast<uint32_t>(f));
      const std::vector<double> want = max_min(capacity, route, penalty, bound, on);
      for (size_t f = 0; f < flows; ++f)
        if (on[f]) {
          ASSERT_NEAR(net.rate(static_cast<uint32_t>(f)), want[f], 1e-9 * want[f])
              << "trial " << trial << " flow " << f << " at " << net.clock();
          ++checks;
        }
    }
  }
  EXPECT_GT(checks, 10000); // the events came, at every size
}

// Every rate after every re-solve of real frames equals a whole progressive
// filling's within 1e-9 (FastNetwork::set_check): the flows of a frame
// join in bursts, end together and share long routes as no random set
// here does. Small machines of each family (variants 0, 5 and
// precomposite), and box64 variant 5 on a 4096-PE torus (t3d-256 with
// torus_dims=16,16,8), the smallest frame found where a re-solve once went
// wrong while every other test passed.
TEST(MimdFastNetwork, FramesRatesEqualAWholeSolve) {
  SimulationOptions so;
  so.mimd_fidelity = Fidelity::fast;
  so.mimd_fast_network_check = true;
  for (const char* platform : {"tests/mimd_platforms/torus-128.xml", "tests/mimd_platforms/fat-tree-64.xml",
                               "tests/mimd_platforms/dragonfly-64.xml", "platforms/t3d-256.xml"})
    for (const auto& [volume, threshold] : {std::pair<const char*, double>{"box64", 0}, {"brain64", 97}}) {
      const json r = test::frame_reports(platform, volume, {"0", "5", "precomposite"}, threshold, so);
      EXPECT_EQ(r.size(), 3u) << platform << " " << volume;
    }
  const json r = test::frame_reports("tests/mimd_platforms/torus-4096.xml", "box64", {"5"}, 0, so);
  EXPECT_EQ(r.size(), 1u);
}

// Flows that join together on a link that fixed a flow (made dirty as the
// first of them is looked at) and on a slack link: the slack link must see
// them rise. P on T (capacity 1), Q on S (0.5) and U (0.45), fixed by U;
// then A on T and B on T and S join at t = 1, as R, on no shared link,
// ends (so that the re-solve starts from level 0 and follows B from the
// first link made dirty). S fills first: Q = B = 1/4, then T gives P and
// A 3/8 each (not B a third from T and S over its capacity). Exact to
// rounding.
TEST(FastNetwork, FlowsJoiningTogetherCountOnTheirSlackLinks) {
  FastNetwork net;
  const uint32_t t = net.add_link(1), s = net.add_link(0.5), u = net.add_link(0.45);
  net.add_flow(0, {t}, 1, 10, 100);    // P
  net.add_flow(0, {s, u}, 1, 10, 100); // Q
  net.add_flow(1, {t}, 1, 10, 100);    // A
  net.add_flow(1, {t, s}, 1, 10, 100); // B
  net.add_flow(0, {}, 1, 1, 1);        // R: ends at 1
  net.advance_to(0.5, [](uint32_t, double) {});
  EXPECT_NEAR(net.rate(1), 0.45, 1e-12);
  net.advance_to(1, [](uint32_t, double) {});
  EXPECT_TRUE(net.ended(4));
  const std::vector<double> want = max_min({1, 0.5, 0.45}, {{t}, {s, u}, {t}, {t, s}}, {1, 1, 1, 1},
                                           {10, 10, 10, 10}, {true, true, true, true});
  EXPECT_NEAR(want[1], 0.25, 1e-12); // the reference itself
  EXPECT_NEAR(want[0], 0.375, 1e-12);
  for (uint32_t f = 0; f < 4; ++f)
    EXPECT_NEAR(net.rate(f), want[f], 1e-12) << f;
}

// Frames with the fast fidelity against the reference on the torus, the
// fat tree and the dragonfly at 16 and 64 PEs, box64 and brain64,
// variants 5 and precomposite: every frame and set-up time within 1 %, the
// fast fidelity's target (measured here: 4.5e-4 at most, dragonfly-16 box64
// variant 5, SimGrid's 1e-9 s event precision: 6.3e-7 with
// surf/precision 1e-12 on both; the tori and fat trees 1e-4 at most), and
// every count equal: the network's messages and bytes, the
// sample records, the nodes and the balancing's moves, which follow the
// program's clock when a PE's received nodes order its work list.
TEST(MimdFastNetwork, FramesAgreeWithTheReferenceWithinOnePercentCountsEqual) {
  const std::vector<std::string> variants = {"5", "precomposite"};
  for (const char* platform : {"platforms/t3d-16.xml", "tests/mimd_platforms/torus-64.xml",
                               "tests/mimd_platforms/fat-tree-16.xml", "tests/mimd_platforms/fat-tree-64.xml",
                               "platforms/dragonfly-16.xml", "tests/mimd_platforms/dragonfly-64.xml"})
    for (const auto& [volume, threshold] : {std::pair<const char*, double>{"box64", 0}, {"brain64", 97}}) {
      const json ref = test::mimd_frames(platform, Fidelity::reference, volume, variants, threshold);
      const json fast = test::mimd_frames(platform, Fidelity::fast, volume, variants, threshold);
      ASSERT_EQ(ref.size(), variants.size());
      ASSERT_EQ(fast.size(), variants.size());
      for (size_t i = 0; i < variants.size(); ++i) {
        const std::string what = std::string(platform) + " " + volume + " variant " + variants[i];
        const json &r = ref[i], &f = fast[i];
        for (const char* t : {"rotation", "compositing", "total", "preprocessing", "load_balancing"}) {
          const double rv = r["time_s"][t].get<double>(), fv = f["time_s"][t].get<double>();
          EXPECT_NEAR(fv, rv, 0.01 * rv) << what << " " << t;
        }
        for (const char* n : {"messages", "bytes", "sample_records"})
          EXPECT_EQ(f["network"][n], r["network"][n]) << what << " " << n;
        EXPECT_EQ(f["nodes"]["total"], r["nodes"]["total"]) << what;
        EXPECT_EQ(f["nodes"]["max_per_pe"], r["nodes"]["max_per_pe"]) << what;
        for (const char* n : {"bytes", "nodes_moved", "transfers", "steals"})
          EXPECT_EQ(f["load_balancing"][n], r["load_balancing"][n]) << what << " " << n;
      }
    }
}
