// The load-balancing planners of core/balance_plan.hpp, by hand: every
// expected move below is worked out from the rules in the header, not read
// back from the implementation. Pure: no machine, no SimGrid.
#include <algorithm>
#include <cmath>
#include <numeric>

#include <gtest/gtest.h>

#include "balance_plan.hpp"

using namespace pwsim;

namespace {

// The X-net of a rows x cols torus.
NeighbourFn torus(uint32_t rows, uint32_t cols) {
  return [g = PeGrid{rows, cols}](uint32_t p, int d) { return torus_neighbour(g, p, d); };
}

} // namespace

TEST(StaticBalancePlan, AlreadyBalancedMovesNothing) {
  const StaticPlan plan = plan_static_balance({2, 2, 2, 2}, 4);
  EXPECT_TRUE(plan.moves.empty());
  EXPECT_EQ(plan.iterations, 1u); // one round of reductions finds nothing to do
  // Within one node of each other: nothing to gain either.
  EXPECT_TRUE(plan_static_balance({3, 2, 3, 2}, 4).moves.empty());
}

TEST(StaticBalancePlan, OnePeHoldingAll) {
  // 8 nodes on 4 PEs: target 2. Round 1: most PE 0 (8), fewest PE 1 (the
  // first 0); difference 8 > slack 4: move 4 -> {4, 4, 0, 0}. Round 2: most
  // PE 0 (the first 4), fewest PE 2; difference 4 is not above the slack:
  // move the excess 4 - 2 = 2 -> {2, 4, 2, 0}. Round 3: PE 1 to PE 3, 2
  // nodes -> {2, 2, 2, 2}. Round 4: the most is the target: stop.
  const StaticPlan plan = plan_static_balance({8, 0, 0, 0}, 4);
  EXPECT_EQ(plan.moves, (std::vector<NodeMove>{{0, 1, 4}, {0, 2, 2}, {1, 3, 2}}));
  EXPECT_EQ(plan.iterations, 4u);
}

TEST(StaticBalancePlan, SlackGreaterThanTheDifference) {
  // {5, 1}, slack 10: target 3; difference 4 <= 10, so the excess 5 - 3 = 2
  // moves (at most half the difference, 2) -> {3, 3}.
  StaticPlan plan = plan_static_balance({5, 1}, 10);
  EXPECT_EQ(plan.moves, (std::vector<NodeMove>{{0, 1, 2}}));
  EXPECT_EQ(plan.iterations, 2u);
  // {7, 5, 0}, slack 10: target 4. Excess 3 (half the difference 7 is 3)
  // from PE 0 to PE 2 -> {4, 5, 3}; then the excess 1 from PE 1 to PE 2.
  plan = plan_static_balance({7, 5, 0}, 10);
  EXPECT_EQ(plan.moves, (std::vector<NodeMove>{{0, 2, 3}, {1, 2, 1}}));
  EXPECT_EQ(plan.iterations, 3u);
}

TEST(StaticBalancePlan, SlackOneMovesOneNodeARound) {
  // {9, 0, 0}, slack 1: target 3, one node a round from the most to the
  // first of the fewest: {8,1,0} {7,1,1} {6,2,1} {5,2,2} {4,3,2} {3,3,3}.
  const StaticPlan plan = plan_static_balance({9, 0, 0}, 1);
  EXPECT_EQ(plan.moves,
            (std::vector<NodeMove>{{0, 1, 1}, {0, 2, 1}, {0, 1, 1}, {0, 2, 1}, {0, 1, 1}, {0, 2, 1}}));
  EXPECT_EQ(plan.iterations, 7u);
}

TEST(StaticBalancePlan, SlackZeroStillMovesOne) {
  // {4, 0}, slack 0: the difference exceeds it, so min(0, ...) is raised to
  // one node: {3, 1}, then {2, 2}.
  const StaticPlan plan = plan_static_balance({4, 0}, 0);
  EXPECT_EQ(plan.moves, (std::vector<NodeMove>{{0, 1, 1}, {0, 1, 1}}));
  EXPECT_EQ(plan.iterations, 3u);
}

TEST(StaticBalancePlan, NoPesOrNoNodes) {
  EXPECT_TRUE(plan_static_balance({}, 4).moves.empty());
  EXPECT_EQ(plan_static_balance({}, 4).iterations, 0u);
  EXPECT_TRUE(plan_static_balance({0, 0, 0}, 4).moves.empty());
  EXPECT_EQ(plan_static_balance({0, 0, 0}, 4).iterations, 1u);
}

// Fractional means (issue 31): the stopping cap is ceil(total / PEs), and
// the excess moved below the slack is rounded down.
TEST(StaticBalancePlan, FractionalMeanStopsAtTheCeiling) {
  // {2, 2, 2, 0}: total 6, mean 1.5, cap ceil(1.5) = 2: the most is already
  // at the cap, so nothing moves (a cap of floor(1.5) = 1 would move one).
  StaticPlan plan = plan_static_balance({2, 2, 2, 0}, 4);
  EXPECT_TRUE(plan.moves.empty());
  EXPECT_EQ(plan.iterations, 1u);
  // {5, 0, 0, 0}, slack 10: mean 1.25, cap 2. Round 1: difference 5 is
  // within the slack: the excess floor(5 - 1.25) = 3, at most half the
  // difference (2): 2 to PE 1 -> {3, 2, 0, 0}. Round 2: floor(3 - 1.25) = 1
  // to PE 2 -> {2, 2, 1, 0}. Round 3: the most (2) is the cap: stop, PE 3
  // left empty.
  plan = plan_static_balance({5, 0, 0, 0}, 10);
  EXPECT_EQ(plan.moves, (std::vector<NodeMove>{{0, 1, 2}, {0, 2, 1}}));
  EXPECT_EQ(plan.iterations, 3u);
}

TEST(StaticBalancePlan, FractionalExcessIsRoundedDown) {
  // {7, 0, 0}, slack 10: mean 7/3, cap 3. Round 1: floor(7 - 2.33) = 4,
  // at most half the difference: 3 to PE 1 -> {4, 3, 0}. Round 2: most PE 0
  // (4), fewest PE 2: floor(4 - 2.33) = 1 (not 2) -> {3, 3, 1}. Round 3:
  // the most is the cap.
  const StaticPlan plan = plan_static_balance({7, 0, 0}, 10);
  EXPECT_EQ(plan.moves, (std::vector<NodeMove>{{0, 1, 3}, {0, 2, 1}}));
  EXPECT_EQ(plan.iterations, 3u);
}

TEST(TorusNeighbour, EightNeighboursOfACornerWrapAround) {
  // PE 0 is (row 0, col 0) of a 3 x 3 torus; N is row 2, W is col 2.
  const PeGrid g{3, 3};
  const std::vector<uint32_t> expected{6, 7, 1, 4, 3, 5, 2, 8}; // N NE E SE S SW W NW
  for (int d = 0; d < x_net_dirs; ++d)
    EXPECT_EQ(torus_neighbour(g, 0, d), expected[static_cast<size_t>(d)]) << d;
  EXPECT_EQ(torus_neighbour(g, 4, 0), 1u); // the centre's N
  EXPECT_EQ(torus_neighbour(g, 4, 7), 0u); // and NW
}

TEST(DynamicBalancePlan, IdlePeAsksTheFullestNeighbour) {
  // 3 x 3 torus, only the centre (PE 4) idle. Its neighbours N..NW are
  // PEs 1 2 5 8 7 6 3 0 holding 5 1 2 1 1 1 5 3: N (PE 1) has the most (W
  // has as many but comes later); it asks for min(n = 2, 5 - 1) = 2.
  std::vector<uint32_t> left{3, 5, 1, 5, 0, 2, 1, 1, 1};
  const DirRequests asks = plan_dynamic_requests(left, torus(3, 3), 2);
  for (int d = 1; d < x_net_dirs; ++d)
    EXPECT_TRUE(asks[static_cast<size_t>(d)].empty()) << d;
  EXPECT_EQ(asks[0], (std::vector<NodeRequest>{{4, 2}}));
  // PE 1 gives 2 of its 5 and keeps 3; PE 4 now holds 2.
  const ServeResult s = serve_requests(asks[0], 0, left, torus(3, 3));
  EXPECT_EQ(s.gives, (std::vector<NodeGive>{{1, 4, 2}}));
  EXPECT_EQ(s.collisions, 0u);
  EXPECT_EQ(left, (std::vector<uint32_t>{3, 3, 1, 5, 2, 2, 1, 1, 1}));
  // With n = 8 it asks for all but the one the donor keeps.
  EXPECT_EQ(plan_dynamic_requests(std::vector<uint32_t>{3, 5, 1, 5, 0, 2, 1, 1, 1}, torus(3, 3), 8)[0],
            (std::vector<NodeRequest>{{4, 4}}));
}

TEST(DynamicBalancePlan, NobodyToAskWhenNeighboursHoldOneNode) {
  std::vector<uint32_t> left{1, 1, 1, 1, 0, 1, 1, 1, 1};
  const DirRequests asks = plan_dynamic_requests(left, torus(3, 3), 2);
  for (const auto& a : asks)
    EXPECT_TRUE(a.empty());
  const DynamicStep step = plan_dynamic_step(left, torus(3, 3), 2);
  EXPECT_TRUE(step.idle); // the counts are still exchanged
  for (const auto& s : step.served) {
    EXPECT_TRUE(s.gives.empty());
    EXPECT_EQ(s.collisions, 0u);
  }
}

TEST(DynamicBalancePlan, NoIdlePeNoStep) {
  std::vector<uint32_t> left{2, 1, 5, 1};
  const DynamicStep step = plan_dynamic_step(left, torus(2, 2), 2);
  EXPECT_FALSE(step.idle);
  EXPECT_EQ(left, (std::vector<uint32_t>{2, 1, 5, 1}));
}

TEST(DynamicBalancePlan, SecondRequestToADrainedDonorIsACollision) {
  // 3 x 3 torus: PEs 3 and 5 idle, PE 4 between them holds 2, all others 1.
  // PE 3 finds PE 4 to its E (direction 2), PE 5 to its W (direction 6);
  // each asks for min(2, 2 - 1) = 1. E is served first: PE 4 gives its
  // spare node to PE 3; then W finds PE 4 with one node, which it keeps:
  // nothing for PE 5, a collision.
  std::vector<uint32_t> left{1, 1, 1, 0, 2, 0, 1, 1, 1};
  const DirRequests asks = plan_dynamic_requests(left, torus(3, 3), 2);
  EXPECT_EQ(asks[2], (std::vector<NodeRequest>{{3, 1}}));
  EXPECT_EQ(asks[6], (std::vector<NodeRequest>{{5, 1}}));
  const DynamicStep step = plan_dynamic_step(left, torus(3, 3), 2);
  EXPECT_EQ(step.served[2].gives, (std::vector<NodeGive>{{4, 3, 1}}));
  EXPECT_EQ(step.served[2].collisions, 0u);
  EXPECT_TRUE(step.served[6].gives.empty());
  EXPECT_EQ(step.served[6].collisions, 1u);
  EXPECT_EQ(left, (std::vector<uint32_t>{1, 1, 1, 1, 1, 0, 1, 1, 1}));
}

TEST(DynamicBalancePlan, AGiveSmallerThanTheWantIsACollisionButStillGiven) {
  // Requests are made on the step's counts; a donor drained since gives
  // what it can. PE 0 wants 2 from PE 1 (its E on a 1 x 4 ring), which has
  // 2 left and keeps one: it gives 1, and the shortfall is a collision.
  std::vector<uint32_t> left{0, 2, 0, 2};
  const std::vector<NodeRequest> asks{{0, 2}};
  const ServeResult s = serve_requests(asks, 2, left, torus(1, 4));
  EXPECT_EQ(s.gives, (std::vector<NodeGive>{{1, 0, 1}}));
  EXPECT_EQ(s.collisions, 1u);
  EXPECT_EQ(left, (std::vector<uint32_t>{1, 1, 0, 2}));
}

TEST(DynamicBalancePlan, WholeFrameOnTwoPes) {
  // 1 x 2 torus (PE 1's NE is PE 0), PE 0 holds nodes 0..4, n = 1.
  // Step 1: PE 1 idle, asks PE 0 (5 left) for 1: gets node 4. Both run one.
  // Step 2: PE 0 has 3 left (1, 2, 3), PE 1 none: PE 1 gets node 3.
  // Step 3: PE 0 has only node 2 left and keeps it. Then all done.
  const std::vector<uint32_t> counts{5, 0};
  const DynamicOutcome out = play_dynamic_balance(counts, torus(1, 2), 1);
  EXPECT_EQ(out.nodes[0], (std::vector<uint32_t>{0, 1, 2}));
  EXPECT_EQ(out.nodes[1], (std::vector<uint32_t>{4, 3}));
  EXPECT_EQ(out.moved, (std::vector<uint8_t>{0, 0, 0, 1, 1}));
  // n = 2: step 1 moves nodes 3 and 4, the last first; then both lists run out together.
  const DynamicOutcome two = play_dynamic_balance(std::vector<uint32_t>{4, 0}, torus(1, 2), 2);
  EXPECT_EQ(two.nodes[0], (std::vector<uint32_t>{0, 1}));
  EXPECT_EQ(two.nodes[1], (std::vector<uint32_t>{3, 2}));
  EXPECT_EQ(two.moved, (std::vector<uint8_t>{0, 0, 1, 1}));
}

// The planner's rule restated as a scan of every PE a step (the rule as
// the header gives it: the first largest gives to the first smallest),
// against the planner on loads with many ties and an odd PE count.
TEST(StaticBalancePlan, MatchesAScanOfEveryPeOnTiedLoads) {
  const auto scan_plan = [](std::vector<uint32_t> held, uint32_t slack) {
    std::vector<NodeMove> moves;
    const double target = std::accumulate(held.begin(), held.end(), 0.0) / double(held.size());
    const auto cap = static_cast<size_t>(std::ceil(target));
    for (;;) {
      const size_t pmax = size_t(std::max_element(held.begin(), held.end()) - held.begin());
      const size_t pmin = size_t(std::min_element(held.begin(), held.end()) - held.begin());
      const size_t most = held[pmax], fewest = held[pmin];
      if (most <= cap || most - fewest <= 1)
        return moves;
      const size_t diff = most - fewest;
      size_t amount = diff > slack ? slack : static_cast<size_t>(std::floor(most - target));
      amount = std::clamp<size_t>(amount, 1, diff / 2);
      moves.push_back({uint32_t(pmax), uint32_t(pmin), uint32_t(amount)});
      held[pmax] -= uint32_t(amount);
      held[pmin] += uint32_t(amount);
    }
  };
  uint64_t state = 12345; // a fixed linear congruential sequence: loads 0..9 with many ties
  std::vector<uint32_t> held(1000 + 37);
  for (auto& h : held) {
    state = state * 6364136223846793005u + 1442695040888963407u;
    h = uint32_t(state >> 60) % 10;
  }
  for (uint32_t slack : {0u, 1u, 3u, 64u}) {
    const auto want = scan_plan(held, slack);
    const StaticPlan got = plan_static_balance(held, slack);
    ASSERT_GT(want.size(), 100u) << "slack " << slack; // the loads need many steps
    EXPECT_EQ(got.moves, want) << "slack " << slack;
  }
}

namespace {

// The loads after `moves`.
std::vector<uint32_t> after_moves(std::vector<uint32_t> held, const std::vector<NodeMove>& moves) {
  for (const NodeMove& m : moves) {
    held[m.from] -= m.count;
    held[m.to] += m.count;
  }
  return held;
}

// Every pass's moves have distinct senders and distinct receivers, and
// every move is in exactly one pass.
void expect_conflict_free(const PassPlan& plan) {
  std::vector<int> seen(plan.moves.size(), 0);
  for (const auto& pass : plan.passes) {
    std::vector<uint32_t> from, to;
    for (uint32_t i : pass) {
      ++seen[i];
      from.push_back(plan.moves[i].from);
      to.push_back(plan.moves[i].to);
    }
    std::sort(from.begin(), from.end());
    std::sort(to.begin(), to.end());
    EXPECT_EQ(std::adjacent_find(from.begin(), from.end()), from.end()) << "a sender twice in one pass";
    EXPECT_EQ(std::adjacent_find(to.begin(), to.end()), to.end()) << "a receiver twice in one pass";
  }
  EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int n) { return n == 1; }));
}

} // namespace

TEST(StaticPassesPlan, OnePeHoldingAllInPasses) {
  // 8 nodes on 4 PEs: cap 2. PE 0's excess 6 goes to PEs 1, 2, 3 (deficit
  // 2 each), in PE order: three moves of one sender, three passes.
  const PassPlan plan = plan_static_passes({8, 0, 0, 0});
  EXPECT_EQ(plan.moves, (std::vector<NodeMove>{{0, 1, 2}, {0, 2, 2}, {0, 3, 2}}));
  EXPECT_EQ(plan.passes, (std::vector<std::vector<uint32_t>>{{0}, {1}, {2}}));
  // {5, 5, 0, 0, 2}: cap 3; PE 0's excess 2 fills PE 2 to 2 of its 3, PE 1's
  // excess 2 gives PE 2 its last one and PE 3 one (PE 3: 1 of 3).
  const PassPlan two = plan_static_passes({5, 5, 0, 0, 2});
  EXPECT_EQ(two.moves, (std::vector<NodeMove>{{0, 2, 2}, {1, 2, 1}, {1, 3, 1}}));
  // Move 0 in pass 0; move 1 shares receiver 2 with it: pass 1; move 2
  // shares sender 1 with move 1 (pass 1) but not with pass 0: pass 0.
  EXPECT_EQ(two.passes, (std::vector<std::vector<uint32_t>>{{0, 2}, {1}}));
  EXPECT_TRUE(plan_static_passes({2, 2, 2}).moves.empty());
  EXPECT_TRUE(plan_static_passes({}).passes.empty());
}

TEST(StaticPassesPlan, ReachesThePapersLargestLoadInFewPasses) {
  // Loads like an octree's on a grid of PEs (many empty PEs, a few heavy
  // ones) and random ones, on several machine sizes: the paper's one
  // transfer at a time and the passes end with the same largest count (the
  // cap ceil(total / PEs): neither can go below it, and neither stops above
  // it), each PE within one node of the mean or below it, and the passes
  // are conflict-free and far fewer than the paper's transfers.
  uint64_t state = 987654321;
  const auto next = [&state] {
    state = state * 6364136223846793005u + 1442695040888963407u;
    return uint32_t(state >> 33);
  };
  for (uint32_t pes : {64u, 1024u, 4096u, 16384u}) {
    for (int kind = 0; kind < 2; ++kind) {
      std::vector<uint32_t> held(pes);
      for (uint32_t p = 0; p < pes; ++p)
        held[p] = kind == 0 ? (p % 7 == 0 ? next() % 200 : next() % 3) : next() % 50;
      const uint64_t total = std::accumulate(held.begin(), held.end(), uint64_t{0});
      const auto cap = static_cast<uint32_t>((total + pes - 1) / pes);
      const StaticPlan paper = plan_static_balance(held, 4);
      const PassPlan passes = plan_static_passes(held);
      const auto by_paper = after_moves(held, paper.moves), by_passes = after_moves(held, passes.moves);
      const uint32_t most_paper = *std::max_element(by_paper.begin(), by_paper.end());
      const uint32_t most_passes = *std::max_element(by_passes.begin(), by_passes.end());
      EXPECT_EQ(most_passes, cap) << pes << " PEs, kind " << kind;
      EXPECT_EQ(most_paper, most_passes) << pes << " PEs, kind " << kind;
      EXPECT_EQ(std::accumulate(by_passes.begin(), by_passes.end(), uint64_t{0}), total);
      expect_conflict_free(passes);
      if (pes >= 1024) { // a sender's fan-out bounds the passes, not the PE count
        EXPECT_LT(passes.passes.size() * 4, passes.moves.size()) << pes << " PEs, kind " << kind;
      }
      EXPECT_LE(passes.moves.size(), paper.moves.size()) << pes << " PEs, kind " << kind;
    }
  }
}

TEST(RouterPasses, GreedyColouringOfAnyMoves) {
  // A sender to three receivers and a receiver from two senders: the
  // first free pass of both ends, in order.
  const std::vector<NodeMove> moves{{0, 1, 1}, {0, 2, 1}, {3, 2, 1}, {0, 4, 1}, {5, 6, 1}};
  const auto passes = router_passes(moves);
  EXPECT_EQ(passes, (std::vector<std::vector<uint32_t>>{{0, 2, 4}, {1}, {3}}));
}
