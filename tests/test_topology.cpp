#include <algorithm>
#include <set>

#include <gtest/gtest.h>

#include "patterns.hpp"
#include "topology.hpp"

using namespace pwsim;

namespace {
Topology mp2_4k() { return Topology{64, 64, 4, 4}; }
} // namespace

TEST(Topology, NeighboursWrapAroundTheTorus) {
  const Topology t = mp2_4k();
  EXPECT_EQ(t.neighbour(t.pe(0, 0), Dir::N), t.pe(63, 0));
  EXPECT_EQ(t.neighbour(t.pe(0, 0), Dir::W), t.pe(0, 63));
  EXPECT_EQ(t.neighbour(t.pe(0, 0), Dir::NW), t.pe(63, 63));
  EXPECT_EQ(t.neighbour(t.pe(63, 63), Dir::SE), t.pe(0, 0));
  EXPECT_EQ(t.neighbour(t.pe(10, 20), Dir::NE, 3), t.pe(7, 23));
  EXPECT_EQ(t.neighbour(t.pe(10, 20), Dir::S, 64), t.pe(10, 20));
}

TEST(Topology, ADiagonalIsOneHopAndEveryDirectionIsABijection) {
  const Topology t = mp2_4k();
  for (Dir d : all_dirs) {
    std::set<uint32_t> seen;
    for (uint32_t p = 0; p < t.pe_count(); ++p) {
      const uint32_t q = t.neighbour(p, d);
      // One hop moves at most one row and one column (Chebyshev distance 1).
      const int dr = std::abs(static_cast<int>(t.row(q)) - static_cast<int>(t.row(p)));
      const int dc = std::abs(static_cast<int>(t.col(q)) - static_cast<int>(t.col(p)));
      EXPECT_TRUE((dr == 1 || dr == 63 || dr == 0) && (dc == 1 || dc == 63 || dc == 0) && dr + dc > 0);
      seen.insert(q);
    }
    EXPECT_EQ(seen.size(), t.pe_count()) << dir_name(d);
  }
}

TEST(Topology, ClustersAreFourByFourBlocks) {
  const Topology t = mp2_4k();
  EXPECT_EQ(t.channel_count(), 256u);
  EXPECT_EQ(t.cluster_of(t.pe(0, 0)), 0u);
  EXPECT_EQ(t.cluster_of(t.pe(3, 3)), 0u);
  EXPECT_EQ(t.cluster_of(t.pe(0, 4)), 1u);
  EXPECT_EQ(t.cluster_of(t.pe(4, 0)), 16u);
  for (uint32_t p = 0; p < t.pe_count(); ++p)
    EXPECT_EQ(t.pe_of_slot(t.cluster_of(p), t.slot_in_cluster(p)), p);
}

TEST(Patterns, AreBijectionsWhereTheyShouldBe) {
  const Topology t = mp2_4k();
  for (const auto& name : router_pattern_names()) {
    const auto dst = router_pattern(t, name, 7);
    ASSERT_TRUE(dst.has_value()) << name;
    std::set<uint32_t> s(dst->begin(), dst->end());
    EXPECT_EQ(s.size(), name == "all-to-one" ? 1u : t.pe_count()) << name;
  }
  EXPECT_FALSE(router_pattern(t, "no-such-pattern", 1).has_value());
  EXPECT_FALSE(router_pattern(Topology{32, 64, 4, 4}, "transpose", 1).has_value());
}

TEST(Patterns, RandomPermutationIsDeterministicPerSeed) {
  EXPECT_EQ(random_permutation(4096, 1), random_permutation(4096, 1));
  EXPECT_NE(random_permutation(4096, 1), random_permutation(4096, 2));
  auto p = random_permutation(4096, 5);
  std::sort(p.begin(), p.end());
  for (uint32_t i = 0; i < p.size(); ++i)
    EXPECT_EQ(p[i], i);
}

// The looked-up clusters are the Topology's own, on square and oblong
// grids and clusters (a slip in the table's index would move PEs between
// channels, which the router's counts would show only in part).
TEST(ClusterIndex, IsTheTopologysArithmetic) {
  for (const Topology& t : {Topology{64, 64, 4, 4}, Topology{128, 128, 4, 4}, Topology{32, 64, 4, 2},
                            Topology{24, 40, 2, 8}}) {
    const ClusterIndex c(t);
    ASSERT_EQ(c.channel_count(), t.channel_count());
    for (uint32_t pe = 0; pe < t.pe_count(); ++pe) {
      ASSERT_EQ(c.cluster_of(pe), t.cluster_of(pe)) << t.rows << "x" << t.cols << " PE " << pe;
      ASSERT_EQ(c.slot_in_cluster(pe), t.slot_in_cluster(pe)) << t.rows << "x" << t.cols << " PE " << pe;
    }
  }
}
