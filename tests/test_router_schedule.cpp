#include <algorithm>
#include <set>

#include <gtest/gtest.h>

#include "patterns.hpp"
#include "router_schedule.hpp"

using namespace pwsim;

namespace {

Topology mp2_4k() { return Topology{64, 64, 4, 4}; }

std::vector<RouterRequest> requests(const std::vector<uint32_t>& dst) {
  std::vector<RouterRequest> r;
  for (uint32_t p = 0; p < dst.size(); ++p)
    r.push_back({p, dst[p]});
  return r;
}

// Invariants of any schedule: every message exactly once, a pass never
// uses a source or destination channel twice.
void check_invariants(const Topology& t, const std::vector<RouterRequest>& req, const RouterSchedule& s) {
  std::vector<int> count(req.size(), 0);
  for (uint32_t pass = 0; pass < s.passes; ++pass) {
    std::set<uint32_t> src, dst;
    for (const auto& c : s.pass(pass)) {
      EXPECT_TRUE(src.insert(c.src_channel).second);
      EXPECT_TRUE(dst.insert(c.dst_channel).second);
      EXPECT_EQ(c.src_channel, t.cluster_of(req[c.message].src_pe));
      EXPECT_EQ(c.dst_channel, t.cluster_of(req[c.message].dst_pe));
      EXPECT_EQ(s.pass_of[c.message], pass);
      ++count[c.message];
    }
  }
  for (int c : count)
    EXPECT_EQ(c, 1);
}

} // namespace

TEST(RouterSchedule, ConflictFreePermutationTakesOnePassPerClusterSlot) {
  const Topology t = mp2_4k();
  const auto req = requests(*router_pattern(t, "conflict-free", 1));
  const auto s = schedule_router(t, req);
  check_invariants(t, req, s);
  EXPECT_EQ(s.passes, 16u);
  EXPECT_EQ(s.collisions, 0u);
}

TEST(RouterSchedule, AllToOneSerialisesOnTheDestinationChannel) {
  const Topology t{8, 8, 4, 4}; // 4 channels of 16 PEs
  const auto req = requests(*router_pattern(t, "all-to-one", 1));
  const auto s = schedule_router(t, req);
  check_invariants(t, req, s);
  EXPECT_EQ(s.passes, 64u);
  // Pass t has min(4, busy channels) offers and one grant. Channels empty
  // one at a time (rotating priority grants them in turn), so the refused
  // offers are sum over passes of (busy channels - 1): 16 passes each with
  // 4, 3, 2 busy channels... counted by hand below.
  uint64_t expected = 0;
  {
    std::vector<int> left{16, 16, 16, 16};
    for (uint32_t pass = 0; pass < 64; ++pass) {
      int busy = 0;
      for (int l : left)
        busy += l > 0;
      expected += static_cast<uint64_t>(busy - 1);
      // the winner: first busy channel at or after pass mod 4
      for (int i = 0; i < 4; ++i) {
        const int c = static_cast<int>((pass + static_cast<uint32_t>(i)) % 4);
        if (left[static_cast<size_t>(c)] > 0) {
          --left[static_cast<size_t>(c)];
          break;
        }
      }
    }
  }
  EXPECT_EQ(s.collisions, expected);
}

TEST(RouterSchedule, HandWorkedCollision) {
  // Two channels (8x4 grid, 4x4 clusters). Channel 0's slot-0 PE and
  // channel 1's slot-0 PE both want channel 0 in pass 0: channel 0 has
  // priority in pass 0, channel 1 collides once and goes in pass 1.
  const Topology t{4, 8, 4, 4};
  const std::vector<RouterRequest> req{{t.pe(0, 0), t.pe(1, 1)}, {t.pe(0, 4), t.pe(2, 2)}};
  const auto s = schedule_router(t, req);
  check_invariants(t, req, s);
  EXPECT_EQ(s.passes, 2u);
  EXPECT_EQ(s.collisions, 1u);
  EXPECT_EQ(s.pass_of[0], 0u);
  EXPECT_EQ(s.pass_of[1], 1u);
}

TEST(RouterSchedule, FifoWithinAChannel) {
  const Topology t = mp2_4k();
  const auto req = requests(*router_pattern(t, "random", 3));
  const auto s = schedule_router(t, req);
  check_invariants(t, req, s);
  // Messages of one source channel leave in slot order.
  for (uint32_t p = 0; p < t.pe_count(); ++p)
    for (uint32_t q = p + 1; q < t.pe_count(); ++q)
      if (t.cluster_of(p) == t.cluster_of(q) && t.slot_in_cluster(p) < t.slot_in_cluster(q)) {
        EXPECT_LT(s.pass_of[p], s.pass_of[q]);
        break;
      }
}

TEST(RouterSchedule, RandomPermutationNeedsMorePassesThanItsBusiestChannel) {
  const Topology t = mp2_4k();
  const auto dst = *router_pattern(t, "random", 1);
  const auto s = schedule_router(t, requests(dst));
  std::vector<uint32_t> in(t.channel_count(), 0);
  for (uint32_t p = 0; p < dst.size(); ++p)
    ++in[t.cluster_of(dst[p])];
  const uint32_t busiest = *std::max_element(in.begin(), in.end());
  EXPECT_GE(s.passes, std::max(busiest, 16u));
  EXPECT_GT(s.collisions, 0u);
}

TEST(RouterSchedule, EmptyRequestListHasNoPass) {
  const auto s = schedule_router(mp2_4k(), {});
  EXPECT_EQ(s.passes, 0u);
  EXPECT_EQ(s.collisions, 0u);
}
