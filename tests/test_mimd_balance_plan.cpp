// The MIMD static balance plan (algorithms/core/mimd_balance_plan.hpp):
// pure, no SimGrid. Expected moves are worked out by hand in the comments.
#include <gtest/gtest.h>

#include "mimd_balance_plan.hpp"

using namespace pwsim;

using Moves = std::vector<BalanceMove>;

// Counts {10, 0, 2, 0}: total 12, cap ceil(12 / 4) = 3. PE 0 fills PE 1
// (0 -> 3: 3 nodes), PE 2 (2 -> 3: 1) and PE 3 (0 -> 3: 3), ending at 3.
TEST(MimdBalancePlan, OneDonorFillsTheOthersInPeOrder) {
  EXPECT_EQ(plan_balance({10, 0, 2, 0}), (Moves{{0, 1, 3}, {0, 2, 1}, {0, 3, 3}}));
}

// Counts {0, 7, 0, 5}: cap 3. PE 1 gives 3 to PE 0 and its last 1 to PE 2;
// PE 3 then tops PE 2 up from 1 to 3 with 2.
TEST(MimdBalancePlan, TwoDonorsShareAReceiver) {
  EXPECT_EQ(plan_balance({0, 7, 0, 5}), (Moves{{1, 0, 3}, {1, 2, 1}, {3, 2, 2}}));
}

// Counts {5, 0, 0}: total 5, cap ceil(5 / 3) = 2. PE 1 gets 2, PE 2 the 1
// left above PE 0's cap: PE 2 ends below the cap.
TEST(MimdBalancePlan, UnevenTotalLeavesTheLastReceiverShort) {
  EXPECT_EQ(plan_balance({5, 0, 0}), (Moves{{0, 1, 2}, {0, 2, 1}}));
}

TEST(MimdBalancePlan, NothingToMove) {
  EXPECT_EQ(plan_balance({}), Moves{});
  EXPECT_EQ(plan_balance({0, 0, 0, 0}), Moves{});
  EXPECT_EQ(plan_balance({3, 3, 3, 3}), Moves{});
  // {4, 3, 3, 2}: cap ceil(12 / 4) = 3; PE 0 gives its 1 to PE 3.
  EXPECT_EQ(plan_balance({4, 3, 3, 2}), (Moves{{0, 3, 1}}));
  EXPECT_EQ(plan_balance({7}), Moves{});
}

// Unit weights (balancing by count): each move takes exactly its amount of
// the donor's last nodes, while nodes last.
TEST(MimdBalancePlan, ByCountTakesExactlyTheAmount) {
  EXPECT_EQ(nodes_per_move(std::vector<uint64_t>(10, 1), {3, 1, 3}), (std::vector<uint32_t>{3, 1, 3}));
  EXPECT_EQ(nodes_per_move({1, 1}, {3}), (std::vector<uint32_t>{2}));
  EXPECT_EQ(nodes_per_move({}, {2, 1}), (std::vector<uint32_t>{0, 0}));
}

// By work, unequal node costs. PE 0 holds nodes costing {10, 10, 40, 5, 5}
// (load 70), PE 1 {10}, PE 2 nothing, PE 3 {20}: total 100, cap 25.
// Plan: PE 0 gives 15 to PE 1 (10 -> 25), 25 to PE 2, 5 to PE 3 (20 -> 25).
// Nodes, from the back of PE 0's list:
//  - 15: the 5 (sent 5), the 5 (sent 10); the 40 would overshoot by 35,
//    stopping falls short by 5: stop. 2 nodes.
//  - 25: the 40 overshoots by 15, stopping falls short by 25: take it. 1 node.
//  - 5: the 10 overshoots by 5, as much as stopping falls short (5): stop.
//    0 nodes (the move's message carries none).
TEST(MimdBalancePlan, ByWorkMovesWholeNodesNearestTheAmount) {
  const std::vector<uint64_t> pe0{10, 10, 40, 5, 5};
  const Moves plan = plan_balance({70, 10, 0, 20});
  EXPECT_EQ(plan, (Moves{{0, 1, 15}, {0, 2, 25}, {0, 3, 5}}));
  std::vector<uint64_t> amounts;
  for (const auto& mv : plan)
    amounts.push_back(mv.amount);
  EXPECT_EQ(nodes_per_move(pe0, amounts), (std::vector<uint32_t>{2, 1, 0}));
}

// A node costing more than twice the amount is never taken; one costing
// less than twice is (overshoot below the shortfall).
TEST(MimdBalancePlan, ByWorkOvershootRule) {
  EXPECT_EQ(nodes_per_move({21}, {10}), (std::vector<uint32_t>{0})); // overshoot 11 >= shortfall 10
  EXPECT_EQ(nodes_per_move({19}, {10}), (std::vector<uint32_t>{1})); // overshoot 9 < 10
  EXPECT_EQ(nodes_per_move({20}, {10}), (std::vector<uint32_t>{0})); // a tie: stop
  // {3, 8, 4}, amount 10: the 4 (sent 4), then the 8 overshoots by 2, short by 6: take (12).
  EXPECT_EQ(nodes_per_move({3, 8, 4}, {10}), (std::vector<uint32_t>{2}));
}

// Fractional means (issue 31), for counts and for costs alike: the cap is
// ceil(total / PEs). {2, 2, 2, 0}: mean 1.5, cap 2: no PE is above it, no
// move (a cap of 1 would move three nodes to PE 3).
TEST(MimdBalancePlan, FractionalMeanCapIsTheCeiling) {
  EXPECT_EQ(plan_balance({2, 2, 2, 0}), Moves{});
  // Costs {10, 10, 10, 0}: mean 7.5, cap 8: each of PEs 0-2 gives its 2
  // above the cap to PE 3, which ends at 6, below the cap.
  EXPECT_EQ(plan_balance({10, 10, 10, 0}), (Moves{{0, 3, 2}, {1, 3, 2}, {2, 3, 2}}));
  // {9, 0}: mean 4.5, cap 5: 4 move, not 5 (and PE 0 keeps the cap).
  EXPECT_EQ(plan_balance({9, 0}), (Moves{{0, 1, 4}}));
}
