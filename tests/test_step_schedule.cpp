#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <map>
#include <set>
#include <stdexcept>
#include <thread>

#include <gtest/gtest.h>

#include "patterns.hpp"
#include "layout_index.hpp"
#include "step_schedule.hpp"
#include "variant0.hpp"

using namespace pwsim;

namespace {

// The left-major sinks of the union of `d` permutations of n: left vertex
// i's k-th edge goes to perms[k][i].
std::vector<uint32_t> union_of(const std::vector<std::vector<uint32_t>>& perms, uint32_t n) {
  const auto d = static_cast<uint32_t>(perms.size());
  std::vector<uint32_t> sinks(uint64_t{n} * d);
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t k = 0; k < d; ++k)
      sinks[uint64_t{i} * d + k] = perms[k][i];
  return sinks;
}

// Every colour class is a perfect matching: each left and each right
// vertex has exactly one edge of each colour.
void expect_matchings(const std::vector<uint32_t>& sinks, const std::vector<uint32_t>& colour, uint32_t n, uint32_t d) {
  ASSERT_EQ(colour.size(), sinks.size());
  std::vector<std::vector<uint8_t>> left(d, std::vector<uint8_t>(n, 0)), right = left;
  for (size_t e = 0; e < sinks.size(); ++e) {
    ASSERT_LT(colour[e], d);
    EXPECT_EQ(left[colour[e]][e / d]++, 0) << "colour " << colour[e] << " twice at source " << e / d;
    EXPECT_EQ(right[colour[e]][sinks[e]]++, 0) << "colour " << colour[e] << " twice at sink " << sinks[e];
  }
}

// The colouring's rule, written plainly (maps of bundles, no scratch
// kept between splits). An edge's bundle is its two ends. A part of degree
// d gives half of each bundle's edges to each half; the last edge of each
// bundle with an odd count is oriented along cycles: each vertex's such
// edges are paired (a left vertex's in the order of their sinks, a right
// vertex's in the order of their sources; the first with the second, and
// so on), a cycle leaving a vertex by the pair of the edge it came in by,
// and starting at the lowest such edge (left-major) not yet on one: from
// left to right to the first half (the lower colours). A bundle's edges,
// in the order of their places, take its colours in increasing order.
using Bundle = std::pair<uint32_t, uint32_t>; // (left end, right end)

void reference_split(const std::map<Bundle, uint32_t>& part, uint32_t n, uint32_t d, uint32_t base,
                     std::map<Bundle, std::vector<uint32_t>>& colours) {
  if (d == 1) {
    for (const auto& [b, m] : part) {
      ASSERT_EQ(m, 1u);
      colours[b].push_back(base);
    }
    return;
  }
  std::vector<Bundle> odd;
  for (const auto& [b, m] : part)
    if (m % 2)
      odd.push_back(b);
  std::vector<std::vector<uint32_t>> at_left(n), at_right(n); // each vertex's odd edges, lowest other end first
  for (uint32_t k = 0; k < odd.size(); ++k) {
    at_left[odd[k].first].push_back(k);
    at_right[odd[k].second].push_back(k);
  }
  // A vertex's odd edges are paired, its first with its second and so on:
  // a cycle that comes in by one leaves by its pair.
  const auto pair_of = [](const std::vector<uint32_t>& at, uint32_t k) {
    const auto place = static_cast<size_t>(std::find(at.begin(), at.end(), k) - at.begin());
    return at.at(place ^ 1);
  };
  std::vector<int> to_first(odd.size(), -1);
  for (uint32_t start = 0; start < odd.size(); ++start) {
    if (to_first[start] >= 0)
      continue;
    uint32_t k = start;
    do {
      ASSERT_LT(to_first[k], 0) << "a cycle met an edge twice";
      to_first[k] = 1; // left to right
      const uint32_t back = pair_of(at_right[odd[k].second], k);
      to_first[back] = 0;
      k = pair_of(at_left[odd[back].first], back);
    } while (k != start);
  }
  std::map<Bundle, uint32_t> half[2];
  for (const auto& [b, m] : part) {
    uint32_t got[2] = {m / 2, m / 2};
    if (m % 2)
      ++got[to_first[std::lower_bound(odd.begin(), odd.end(), b) - odd.begin()] ? 0 : 1];
    for (int h : {0, 1})
      if (got[h])
        half[h][b] = got[h];
  }
  reference_split(half[0], n, d / 2, base, colours);
  reference_split(half[1], n, d / 2, base + d / 2, colours);
}

std::vector<uint32_t> reference_colouring(const std::vector<uint32_t>& sinks, uint32_t n, uint32_t d) {
  std::map<Bundle, uint32_t> whole;
  for (uint32_t i = 0; i < sinks.size(); ++i)
    ++whole[{i / d, sinks[i]}];
  std::map<Bundle, std::vector<uint32_t>> colours;
  reference_split(whole, n, d, 0, colours);
  std::vector<uint32_t> out(sinks.size(), UINT32_MAX);
  std::map<Bundle, size_t> taken;
  for (uint32_t i = 0; i < sinks.size(); ++i) {
    const Bundle b{i / d, sinks[i]};
    auto& cs = colours[b];
    std::sort(cs.begin(), cs.end());
    out[i] = cs.at(taken[b]++);
  }
  return out;
}

// Left-major sinks like a frame's: left vertex i of an m x m grid sends
// its `d` edges to the vertices of the block of its grid position shifted
// by (dx, dy) and its neighbours, in runs (bundles of many edges).
std::vector<uint32_t> shifted_blocks(uint32_t m, uint32_t d, uint32_t seed) {
  std::vector<std::vector<uint32_t>> perms;
  const uint32_t n = m * m;
  for (uint32_t k = 0; k < d; ++k) {
    const uint32_t dx = (seed + k / 4) % 3, dy = (seed + k / 8) % 2;
    std::vector<uint32_t> p(n);
    for (uint32_t i = 0; i < n; ++i)
      p[i] = ((i / m + dy) % m) * m + (i % m + dx) % m;
    perms.push_back(p);
  }
  return union_of(perms, n);
}

} // namespace

// The colours are the rule's (reference_split), edge for edge: they decide
// the router's timings (the VP order), so a faster colouring must give the
// same ones. Degrees 2 to 64, simple graphs and multigraphs, one thread
// and two.
TEST(StepSchedule, ColoursAreThePairingRulesEdgeForEdge) {
  for (const auto& [n, d, repeats] : std::vector<std::array<uint32_t, 3>>{
           {64, 2, 0}, {64, 4, 0}, {200, 8, 3}, {128, 16, 0}, {128, 32, 10}, {256, 64, 0}, {96, 64, 20}}) {
    std::vector<std::vector<uint32_t>> perms;
    for (uint64_t k = 0; k < d; ++k)
      perms.push_back(random_permutation(n, 7 + (repeats ? k % repeats : k)));
    const auto sinks = union_of(perms, n);
    const auto want = reference_colouring(sinks, n, d);
    for (unsigned threads : {1u, 2u})
      EXPECT_EQ(edge_colour_regular_bipartite(n, n, sinks, d, threads), want) << n << " x " << d << ", " << threads;
  }
  for (uint32_t seed : {0u, 1u}) { // bundles of up to 16 edges, as a frame's
    const auto sinks = shifted_blocks(12, 64, seed);
    EXPECT_EQ(edge_colour_regular_bipartite(144, 144, sinks, 64, 2), reference_colouring(sinks, 144, 64)) << seed;
  }
}

// Every colour class of the colouring is a perfect matching and there are
// `degree` of them, on several sizes (random unions, shifted blocks with
// bundles of many edges): each of the V steps of the VP order is a
// permutation of the PEs.
TEST(StepSchedule, DegreeManyColoursEachAMatchingOnSeveralSizes) {
  for (const auto& [n, d] : std::vector<std::array<uint32_t, 2>>{{1, 8}, {2, 2}, {17, 4}, {300, 16}, {1000, 128}}) {
    std::vector<std::vector<uint32_t>> perms;
    for (uint64_t k = 0; k < d; ++k)
      perms.push_back(random_permutation(n, 40 + k % 5));
    const auto sinks = union_of(perms, n);
    expect_matchings(sinks, edge_colour_regular_bipartite(n, n, sinks, d, 2), n, d);
  }
  for (const auto& [m, d] : std::vector<std::array<uint32_t, 2>>{{8, 256}, {32, 32}, {16, 1024}}) {
    const auto sinks = shifted_blocks(m, d, m);
    expect_matchings(sinks, edge_colour_regular_bipartite(m * m, m * m, sinks, d, 2), m * m, d);
  }
}

TEST(StepSchedule, ColoursARegularMultigraphIntoMatchings) {
  // 8 sources, 8 sinks, degree 4: union of 4 random permutations, with
  // repeated edges (a multigraph).
  std::vector<std::vector<uint32_t>> perms;
  for (uint64_t k = 0; k < 4; ++k)
    perms.push_back(random_permutation(8, k == 3 ? 0 : k)); // seeds 0,1,2,0: a repeated permutation
  const auto sinks = union_of(perms, 8);
  expect_matchings(sinks, edge_colour_regular_bipartite(8, 8, sinks, 4), 8, 4);
}

TEST(StepSchedule, RefusesIrregularGraphs) {
  EXPECT_TRUE(edge_colour_regular_bipartite(2, 2, {0, 1, 1, 1}, 2).empty()); // sink 0 has degree 1
  EXPECT_TRUE(edge_colour_regular_bipartite(1, 1, {0, 0, 0}, 3).empty());    // 3 is not a power of two
  EXPECT_TRUE(edge_colour_regular_bipartite(2, 2, {0, 1, 1}, 2).empty());    // 3 edges for 2 x 2
  EXPECT_TRUE(edge_colour_regular_bipartite(2, 2, {0, 1, 2, 1}, 2).empty()); // no sink 2
}

// Six levels of splits (degree 64) on 256 + 256 vertices, a union of
// random permutations with repeats: every colour class is a perfect
// matching, so every step of the VP order is a permutation of the PEs.
TEST(StepSchedule, DeepSplitsStillGiveMatchings) {
  constexpr uint32_t n = 256, d = 64;
  std::vector<std::vector<uint32_t>> perms;
  for (uint64_t k = 0; k < d; ++k)
    perms.push_back(random_permutation(n, k % 50)); // seeds 0..49, then 0..13 again: repeated edges
  const auto sinks = union_of(perms, n);
  expect_matchings(sinks, edge_colour_regular_bipartite(n, n, sinks, d), n, d);
}

TEST(StepSchedule, DegreeOneIsOneColour) {
  EXPECT_EQ(edge_colour_regular_bipartite(16, 16, random_permutation(16, 3), 1), std::vector<uint32_t>(16, 0));
}

// With threads to spare the halves of a split are coloured at once, each by
// its own cycles: the colours must be those of one thread, edge for edge,
// for any number of threads (a half given the wrong lists, or started
// before its split is done, changes them or breaks a matching).
TEST(StepSchedule, ColoursDoNotDependOnTheThreads) {
  constexpr uint32_t n = 128, d = 32;
  std::vector<std::vector<uint32_t>> perms;
  for (uint64_t k = 0; k < d; ++k)
    perms.push_back(random_permutation(n, 100 + k % 20)); // repeats: a multigraph
  const auto sinks = union_of(perms, n);
  const auto one = edge_colour_regular_bipartite(n, n, sinks, d, 1);
  expect_matchings(sinks, one, n, d);
  for (unsigned threads : {2u, 3u, 4u, 7u, 64u})
    EXPECT_EQ(edge_colour_regular_bipartite(n, n, sinks, d, threads), one) << threads << " threads";
}

// A colouring whose result is no longer wanted stops at its next split
// (a refused platform's frame: HostInputsAhead), on one thread and two.
TEST(StepSchedule, AStopRequestedEndsTheColouringWithStopped) {
  constexpr uint32_t n = 64, d = 16;
  std::vector<std::vector<uint32_t>> perms;
  for (uint64_t k = 0; k < d; ++k)
    perms.push_back(random_permutation(n, 300 + k));
  const auto sinks = union_of(perms, n);
  std::stop_source stop;
  EXPECT_EQ(edge_colour_regular_bipartite(n, n, sinks, d, 1, stop.get_token()).size(), sinks.size());
  stop.request_stop();
  for (unsigned threads : {1u, 2u})
    EXPECT_THROW(edge_colour_regular_bipartite(n, n, sinks, d, threads, stop.get_token()), Stopped) << threads;
}

// A colouring on a team (HostInputsAhead's) is joined part-way by threads
// that were busy when it began: whoever colours a half, and however late
// they come, the colours are those of one thread, edge for edge. The
// joiners come at staggered times, so across the cases some find halves
// on offer and some find the colouring nearly over.
TEST(StepSchedule, ThreadsThatJoinPartWayChangeNoColour) {
  constexpr uint32_t n = 512, d = 64;
  std::vector<std::vector<uint32_t>> perms;
  for (uint64_t k = 0; k < d; ++k)
    perms.push_back(random_permutation(n, 500 + k % 40));
  const auto sinks = union_of(perms, n);
  const auto one = edge_colour_regular_bipartite(n, n, sinks, d, 1);
  expect_matchings(sinks, one, n, d);
  for (unsigned own : {1u, 2u})
    for (unsigned joiners : {1u, 2u, 3u}) {
      HostTeam team;
      std::vector<std::jthread> late;
      for (unsigned j = 0; j < joiners; ++j)
        late.emplace_back([&team, j] {
          std::this_thread::sleep_for(std::chrono::microseconds(200 * j));
          team.help();
        });
      EXPECT_EQ(edge_colour_regular_bipartite(n, n, sinks, d, own, {}, &team), one)
          << own << " own threads, " << joiners << " joining";
      team.close(); // the joiners leave
    }
}

// What a half throws reaches the colouring that offered it, whether a
// helper took the half or the colouring took it back; the helper lives on.
TEST(StepSchedule, WhatAHalfThrowsReachesItsColouring) {
  for (int helpers : {0, 1}) {
    HostTeam team;
    std::vector<std::jthread> helping;
    for (int h = 0; h < helpers; ++h)
      helping.emplace_back([&team] { team.help(); });
    HostTeam::Task half;
    half.run = [] { throw std::runtime_error("out of memory, say"); };
    team.offer(half);
    EXPECT_THROW(team.finish(half), std::runtime_error) << helpers;
    HostTeam::Task next; // a helper that caught the first is still there for the next
    bool ran = false;
    next.run = [&ran] { ran = true; };
    team.offer(next);
    team.finish(next);
    EXPECT_TRUE(ran);
    team.close();
  }
}

// A team's parts cover [0, n) once each, whoever takes them, and the first
// failure reaches the caller only after every part is done (the parts use
// the caller's memory).
TEST(StepSchedule, ATeamsPartsCoverTheRangeOnce) {
  for (unsigned helpers : {0u, 1u, 2u})
    for (size_t n : {size_t{0}, size_t{1}, size_t{7}, size_t{1000}, size_t{4096}}) {
      HostTeam team;
      std::vector<std::jthread> helping;
      for (unsigned h = 0; h < helpers; ++h)
        helping.emplace_back([&team] { team.help(); });
      std::vector<std::atomic<int>> seen(n);
      team.for_parts(n, 100, [&seen](size_t lo, size_t hi) {
        for (size_t i = lo; i < hi; ++i)
          ++seen[i];
      });
      for (size_t i = 0; i < n; ++i)
        ASSERT_EQ(seen[i].load(), 1) << n << " " << i << ", " << helpers << " helpers";
      std::atomic<int> parts_run{0};
      EXPECT_THROW(team.for_parts(4096, 100,
                                  [&parts_run](size_t lo, size_t) {
                                    ++parts_run;
                                    if (lo > 0)
                                      throw std::runtime_error("a part fails");
                                  }),
                   std::runtime_error);
      EXPECT_GE(parts_run.load(), 1); // the caller's own part, at least; the others are done or taken back
      team.close();
    }
}

// Above a million edges the colouring's edges and lists are made in parts
// on its team: the colours stay those of one thread.
TEST(StepSchedule, AColouringMadeInPartsGivesTheOneThreadColours) {
  constexpr uint32_t n = 32768, d = 64; // 2^21 edges: two parts and more
  std::vector<std::vector<uint32_t>> perms;
  for (uint64_t k = 0; k < d; ++k)
    perms.push_back(random_permutation(n, 900 + k % 8));
  const auto sinks = union_of(perms, n);
  const auto one = edge_colour_regular_bipartite(n, n, sinks, d, 1);
  HostTeam team;
  std::jthread joiner([&team] { team.help(); });
  EXPECT_EQ(edge_colour_regular_bipartite(n, n, sinks, d, 1, {}, &team), one);
  EXPECT_EQ(edge_colour_regular_bipartite(n, n, sinks, d, 2), one);
  team.close();
}

// Variant 0's VP plan (variant0.hpp), coloured: each PE visits its own
// points, each once, as in the natural order, and at every step the PEs'
// samples go to distinct PEs (a permutation: every step free of
// destination conflicts), which the natural order's are not. The visits
// are made after the colouring from the assignment made again: this
// checks that they follow the colours.
TEST(StepSchedule, AColouredPlanSendsEveryStepToDistinctPes) {
  const Layout L = make_layout(PeGrid{64, 64}, {64, 64, 64});
  const VpPlan coloured = plan_vp_order(L, {30, 20, 0}, "coloured", 1);
  const VpPlan natural = plan_vp_order(L, {30, 20, 0}, "natural", 1);
  ASSERT_EQ(coloured.schedule, "coloured");
  ASSERT_EQ(natural.schedule, "natural");
  const LayoutIndex idx(L);
  const uint32_t P = L.grid.pe_count(), V = L.voxels_per_pe();
  const auto steps_with_a_clash = [&](const VpPlan& plan) {
    uint32_t clashes = 0;
    std::vector<uint8_t> seen(P);
    for (uint32_t step = 0; step < V; ++step) {
      std::fill(seen.begin(), seen.end(), 0);
      bool clash = false;
      for (uint32_t p = 0; p < P; ++p) {
        const uint32_t to = idx.pe_of_point(idx.lattice_point(plan.visits[uint64_t{p} * V + step]));
        clash = clash || seen[to];
        seen[to] = 1;
      }
      clashes += clash;
    }
    return clashes;
  };
  EXPECT_EQ(steps_with_a_clash(coloured), 0u);
  EXPECT_GT(steps_with_a_clash(natural), 0u);
  for (uint32_t p = 0; p < P; ++p) {
    std::vector<uint32_t> a(coloured.visits.begin() + uint64_t{p} * V, coloured.visits.begin() + uint64_t{p + 1} * V);
    std::vector<uint32_t> b(natural.visits.begin() + uint64_t{p} * V, natural.visits.begin() + uint64_t{p + 1} * V);
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    ASSERT_EQ(a, b) << "PE " << p;
  }
}
