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
