#include <set>

#include <gtest/gtest.h>

#include "patterns.hpp"
#include "step_schedule.hpp"

using namespace pwsim;

TEST(StepSchedule, ColoursARegularMultigraphIntoMatchings) {
  // 8 sources, 8 sinks, degree 4: union of 4 random permutations, with
  // repeated edges (a multigraph).
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  for (uint64_t k = 0; k < 4; ++k) {
    const auto perm = random_permutation(8, k == 3 ? 0 : k); // seeds 0,1,2,0: a repeated permutation
    for (uint32_t i = 0; i < 8; ++i)
      edges.push_back({i, perm[i]});
  }
  const auto colour = edge_colour_regular_bipartite(8, 8, edges, 4);
  ASSERT_EQ(colour.size(), edges.size());
  for (uint32_t c = 0; c < 4; ++c) {
    std::set<uint32_t> l, r;
    for (size_t e = 0; e < edges.size(); ++e)
      if (colour[e] == c) {
        EXPECT_TRUE(l.insert(edges[e].first).second);
        EXPECT_TRUE(r.insert(edges[e].second).second);
      }
    EXPECT_EQ(l.size(), 8u);
  }
}

TEST(StepSchedule, RefusesIrregularGraphs) {
  const std::vector<std::pair<uint32_t, uint32_t>> edges{{0, 0}, {0, 1}, {1, 1}, {1, 1}};
  EXPECT_TRUE(edge_colour_regular_bipartite(2, 2, edges, 2).empty()); // sink 0 has degree 1
  const std::vector<std::pair<uint32_t, uint32_t>> three{{0, 0}, {0, 0}, {0, 0}};
  EXPECT_TRUE(edge_colour_regular_bipartite(1, 1, three, 3).empty()); // 3 is not a power of two
}

// Six levels of splits (degree 64) on 256 + 256 vertices, a union of
// random permutations with repeats: every colour class is a perfect
// matching, so every step of the VP order is a permutation of the PEs.
TEST(StepSchedule, DeepSplitsStillGiveMatchings) {
  constexpr uint32_t n = 256, d = 64;
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  for (uint64_t k = 0; k < d; ++k) {
    const auto perm = random_permutation(n, k % 50); // seeds 0..49, then 0..13 again: repeated edges
    for (uint32_t i = 0; i < n; ++i)
      edges.push_back({i, perm[i]});
  }
  const auto colour = edge_colour_regular_bipartite(n, n, edges, d);
  ASSERT_EQ(colour.size(), edges.size());
  std::vector<std::vector<uint8_t>> left(d, std::vector<uint8_t>(n, 0)), right = left;
  for (size_t e = 0; e < edges.size(); ++e) {
    ASSERT_LT(colour[e], d);
    EXPECT_EQ(left[colour[e]][edges[e].first]++, 0) << "colour " << colour[e] << " twice at source " << edges[e].first;
    EXPECT_EQ(right[colour[e]][edges[e].second]++, 0) << "colour " << colour[e] << " twice at sink " << edges[e].second;
  }
}

TEST(StepSchedule, DegreeOneIsOneColour) {
  const auto perm = random_permutation(16, 3);
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  for (uint32_t i = 0; i < 16; ++i)
    edges.push_back({i, perm[i]});
  EXPECT_EQ(edge_colour_regular_bipartite(16, 16, edges, 1), std::vector<uint32_t>(16, 0));
}

// With threads to spare the halves of a split are coloured at once, each by
// its own walks: the colours must be those of one thread, edge for edge,
// for any number of threads (a half given the wrong lists, or started
// before its split is done, changes them or breaks a matching).
TEST(StepSchedule, ColoursDoNotDependOnTheThreads) {
  constexpr uint32_t n = 128, d = 32;
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  for (uint64_t k = 0; k < d; ++k) {
    const auto perm = random_permutation(n, 100 + k % 20); // repeats: a multigraph
    for (uint32_t i = 0; i < n; ++i)
      edges.push_back({i, perm[i]});
  }
  const auto one = edge_colour_regular_bipartite(n, n, edges, d, 1);
  ASSERT_EQ(one.size(), edges.size());
  for (unsigned threads : {2u, 3u, 4u, 7u, 64u})
    EXPECT_EQ(edge_colour_regular_bipartite(n, n, edges, d, threads), one) << threads << " threads";
}
