// The processor assignment is a permutation of the lattice for every view,
// its VPs stay near the points they compute, and its per-step destination
// conflicts are counted.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <thread>

#include <gtest/gtest.h>

#include "geometry.hpp"
#include "layout.hpp"
#include "layout_index.hpp"
#include "machine_kernels.hpp"
#include "patterns.hpp"
#include "sampling.hpp"

using namespace pwsim;

namespace {

bool is_permutation_of_lattice(const Assignment& a) {
  std::vector<uint8_t> seen(a.ss_of_voxel.size(), 0);
  for (uint32_t s : a.ss_of_voxel) {
    if (s >= seen.size() || seen[s])
      return false;
    seen[s] = 1;
  }
  return true;
}

// Per VP step, the messages beyond the first to one destination PE.
uint64_t step_conflicts(const Layout& L, const Assignment& a) {
  uint64_t conflicts = 0;
  std::vector<uint32_t> count(L.grid.pe_count());
  for (uint32_t j = 0; j < L.voxels_per_pe(); ++j) {
    std::fill(count.begin(), count.end(), 0u);
    for (uint32_t p = 0; p < L.grid.pe_count(); ++p) {
      const auto q = L.point_of(p, j);
      const uint32_t s = a.ss_of_voxel[linear_index(L.vol, q[0], q[1], q[2])];
      const uint32_t d = L.pe_of_point(s % L.vol[0], (s / L.vol[0]) % L.vol[1], s / (L.vol[0] * L.vol[1]));
      conflicts += count[d]++ > 0;
    }
  }
  return conflicts;
}

Vec3 random_view(SplitMix64& rng) {
  const auto u = [&] { return static_cast<double>(rng.next() >> 11) / 9007199254740992.0 * 360.0 - 180.0; };
  return {u(), u(), u()};
}

} // namespace

TEST(Assignment, IsAPermutationFor1000RandomViews) {
  const Topology topo{64, 64, 4, 4};
  const Layout L = make_layout(topo, {32, 32, 32});
  SplitMix64 rng(2024);
  uint64_t worst_conflicts = 0, total = 0;
  double worst_disp = 0;
  for (int i = 0; i < 1000; ++i) {
    const Vec3 v = random_view(rng);
    const Assignment a = make_assignment(L.vol, v, true);
    ASSERT_TRUE(is_permutation_of_lattice(a)) << v[0] << "," << v[1] << "," << v[2];
    // Rounded shears keep each VP within 3 voxels of its point (per axis)
    // for every view; the halo of 3 is chosen from this bound.
    EXPECT_LT(a.max_displacement, 3.0);
    worst_disp = std::max(worst_disp, a.max_displacement);
    const uint64_t c = step_conflicts(L, a);
    worst_conflicts = std::max(worst_conflicts, c);
    total += c;
  }
  std::printf("1000 random views, 32^3 on 4096 PEs: destination conflicts per frame mean %.1f, max %llu "
              "(of %u messages); max displacement %.3f\n",
              total / 1000.0, static_cast<unsigned long long>(worst_conflicts), 32 * 32 * 32, worst_disp);
  // Regression values of this implementation (seed 2024; no closed form):
  // total 6434700 (mean 6434.7), worst 8962 of 32768 messages, largest
  // displacement 2.895. Exact: counts of a deterministic computation.
  EXPECT_EQ(total, 6434700u);
  EXPECT_EQ(worst_conflicts, 8962u);
  EXPECT_NEAR(worst_disp, 2.895, 5e-4);
}

TEST(Assignment, AxisAnd45DegreeViews) {
  const Topology topo{64, 64, 4, 4};
  const Layout L = make_layout(topo, {64, 64, 64});
  for (double deg : {0.0, 45.0, 90.0, 180.0, 270.0, -45.0})
    for (int axis = 0; axis < 3; ++axis) {
      Vec3 v{0, 0, 0};
      v[axis] = deg;
      const Assignment a = make_assignment(L.vol, v);
      ASSERT_TRUE(is_permutation_of_lattice(a)) << axis << " " << deg;
      const uint64_t c = step_conflicts(L, a);
      std::printf("axis %d %6.1f deg: %6llu destination conflicts per frame, %6llu paired voxels\n", axis, deg,
                  static_cast<unsigned long long>(c), static_cast<unsigned long long>(a.paired));
      // 180 degrees by hand: the rotation maps (x, y, z) to (x, 63 - y,
      // 63 - z) (or the like for the other axes), which maps block b to a
      // mirrored block and slot j of every block to one same mirrored slot:
      // each VP step is a permutation of the PEs, so no conflict and no
      // paired voxel. The 45 and 90 degree counts are regression values of
      // this implementation (measured; the shears' rounding sets them):
      // 45 and -45: 40704 (axes x, z) and 40320 (y), 44800 paired; 90 and
      // 270: 5376 (x, z) and 5888 (y), 4096 paired.
      const double m = std::fmod(std::fabs(deg), 180.0);
      if (m == 0.0) {
        EXPECT_EQ(c, 0u) << axis << " " << deg;
        EXPECT_EQ(a.paired, 0u) << axis << " " << deg;
      } else if (m == 45.0) {
        EXPECT_EQ(c, axis == 1 ? 40320u : 40704u) << axis << " " << deg;
        EXPECT_EQ(a.paired, 44800u) << axis << " " << deg;
      } else {
        EXPECT_EQ(c, axis == 1 ? 5888u : 5376u) << axis << " " << deg;
        EXPECT_EQ(a.paired, 4096u) << axis << " " << deg;
      }
      if (deg == 0.0) {
        // The identity: every VP computes its own point, no conflict.
        EXPECT_EQ(a.paired, 0u);
        EXPECT_EQ(c, 0u);
        for (uint32_t q = 0; q < a.ss_of_voxel.size(); ++q)
          ASSERT_EQ(a.ss_of_voxel[q], q);
      }
    }
}

TEST(Geometry, RotationIsExactAtRightAngles) {
  const Mat3 r = rotation_matrix({90, 0, 0});
  EXPECT_EQ(r[1][1], 0.0);
  EXPECT_EQ(r[1][2], -1.0);
  EXPECT_EQ(r[2][1], 1.0);
  // p = R^T (s - c) + c maps lattice points to lattice points exactly.
  const Vec3 p = backward_map(r, volume_centre({64, 64, 64}), {10, 20, 30});
  EXPECT_EQ(p[0], 10.0);
  EXPECT_EQ(p[1], 30.0);
  EXPECT_EQ(p[2], 43.0);
}

// The shears' rounding without the library call equals std::llround,
// exactly: at every half-way point from -2^20 to 2^20 in steps of 1/2,
// one ulp either side of each, the double just below 0.5, and a million
// values of a fixed-seed generator up to 2^40 in magnitude.
TEST(Geometry, RoundHalfAwayIsLlround) {
  std::vector<double> xs{0.0, -0.0, 0.49999999999999994, -0.49999999999999994, 1e15 + 0.5, -(1e15 + 0.5)};
  for (int64_t k = -(int64_t{1} << 21); k <= (int64_t{1} << 21); ++k) {
    const double h = static_cast<double>(k) / 2;
    xs.insert(xs.end(), {h, std::nextafter(h, -1e300), std::nextafter(h, 1e300)});
  }
  SplitMix64 rng(7);
  for (int i = 0; i < 1000000; ++i) {
    const double u = static_cast<double>(rng.next() >> 11) / 9007199254740992.0; // [0, 1)
    xs.push_back((2 * u - 1) * std::ldexp(1.0, static_cast<int>(rng.next() % 41)));
  }
  size_t wrong = 0;
  for (double x : xs)
    wrong += round_half_away(x) != std::llround(x);
  EXPECT_EQ(wrong, 0u) << "of " << xs.size();
}

// LayoutIndex gives lattice_point's and Layout's numbers for every point
// of volumes on several grids: powers of two, odd dims, padded blocks
// (dims not divisible by the grid), a flat volume and one voxel per PE.
TEST(LayoutIndex, IsTheLayoutsArithmeticAtEveryPoint) {
  const std::vector<std::pair<PeGrid, Dims>> cases{{{64, 64}, {64, 64, 64}},  {{64, 64}, {61, 67, 53}},
                                                    {{32, 32}, {100, 30, 17}}, {{16, 64}, {64, 64, 1}},
                                                    {{8, 8}, {8, 8, 4}},       {{128, 128}, {256, 256, 256}}};
  for (const auto& [grid, dims] : cases) {
    const Layout L = make_layout(grid, dims);
    const LayoutIndex idx(L);
    const uint32_t n = dims[0] * dims[1] * dims[2];
    for (uint32_t s = 0; s < n; ++s) {
      const auto q = lattice_point(dims, s);
      ASSERT_EQ(idx.lattice_point(s), q) << s;
      ASSERT_EQ(idx.pe_of_point(q), L.pe_of_point(q[0], q[1], q[2])) << s;
      ASSERT_EQ(idx.slot_of_point(q), L.slot_of_point(q[0], q[1], q[2])) << s;
    }
  }
  EXPECT_THROW(LayoutIndex(Layout{}), std::invalid_argument);
}

// Above a million voxels the assignment runs in slabs of z on a team: the
// same permutation, pairs and displacement as on one thread.
TEST(Assignment, ATeamGivesTheOneThreadAssignment) {
  const Dims d{128, 130, 132}; // 2.2 million voxels, odd and even sides
  for (const Vec3 view : {Vec3{30, 20, 0}, Vec3{0, 0, 45}, Vec3{170, -35, 80}}) {
    const Assignment one = make_assignment(d, view, true);
    HostTeam team;
    std::jthread joiner([&team] { team.help(); });
    const Assignment shared = make_assignment(d, view, true, &team);
    team.close();
    EXPECT_EQ(shared.ss_of_voxel, one.ss_of_voxel);
    EXPECT_EQ(shared.paired, one.paired);
    EXPECT_EQ(shared.max_displacement, one.max_displacement);
    EXPECT_TRUE(is_permutation_of_lattice(shared));
  }
}
