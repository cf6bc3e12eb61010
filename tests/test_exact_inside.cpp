// Exact node sampling's inside-a-node rule (core/octree_nodes.hpp,
// reads_only_node) on hand-built nodes: a sample takes its node's value
// without interpolation only when every voxel its filter reads lies in
// [origin, origin + size) on every axis. Pure: no machine.
#include <array>

#include <gtest/gtest.h>

#include "octree_nodes.hpp"

using namespace pwsim;

namespace {

// A node of edge `size` at global origin `o`.
HeldNode node_at(std::array<int32_t, 3> o, uint8_t size) {
  HeldNode h{};
  h.node.size = size;
  h.origin = o;
  return h;
}

SamplePoint at(std::array<int64_t, 3> base) {
  SamplePoint sp;
  sp.inside = true;
  sp.base = base;
  sp.frac = {0.5, 0.5, 0.5};
  return sp;
}

} // namespace

// A node of 4^3 voxels at (8, 12, 16): voxels 8..11, 12..15, 16..19.
// Trilinear reads base and base + 1 on each axis, so the bases whose taps
// stay inside are 8..10, 12..14, 16..18; a tap at origin + size (base =
// origin + size - 1) is outside, on each axis alone.
TEST(ExactInsideRule, TrilinearTapAtOriginPlusSizeIsOutsideOnEachAxis) {
  const HeldNode n = node_at({8, 12, 16}, 4);
  EXPECT_TRUE(reads_only_node(at({8, 12, 16}), n, Filter::trilinear));  // the first cell
  EXPECT_TRUE(reads_only_node(at({10, 14, 18}), n, Filter::trilinear)); // the last cell inside
  EXPECT_FALSE(reads_only_node(at({11, 14, 18}), n, Filter::trilinear)); // x tap at 12 = 8 + 4
  EXPECT_FALSE(reads_only_node(at({10, 15, 18}), n, Filter::trilinear)); // y tap at 16 = 12 + 4
  EXPECT_FALSE(reads_only_node(at({10, 14, 19}), n, Filter::trilinear)); // z tap at 20 = 16 + 4
  EXPECT_FALSE(reads_only_node(at({7, 12, 16}), n, Filter::trilinear));  // x tap at 7 < origin
  EXPECT_FALSE(reads_only_node(at({8, 11, 16}), n, Filter::trilinear));  // y tap at 11 < origin
  EXPECT_FALSE(reads_only_node(at({8, 12, 15}), n, Filter::trilinear));  // z tap at 15 < origin
}

// Nearest reads one voxel: inside iff the voxel is one of the node's.
TEST(ExactInsideRule, NearestVoxelAtOriginPlusSizeIsOutside) {
  const HeldNode n = node_at({8, 12, 16}, 2);
  EXPECT_TRUE(reads_only_node(at({9, 13, 17}), n, Filter::nearest));
  EXPECT_FALSE(reads_only_node(at({10, 13, 17}), n, Filter::nearest));
  EXPECT_FALSE(reads_only_node(at({9, 14, 17}), n, Filter::nearest));
  EXPECT_FALSE(reads_only_node(at({9, 13, 18}), n, Filter::nearest));
}

// Tricubic reads base - 1 .. base + 2: a 4^3 node has exactly one base
// whose 64 taps all lie inside (origin + 1 on each axis).
TEST(ExactInsideRule, TricubicNeedsTheWholeFourVoxelReach) {
  const HeldNode n = node_at({8, 12, 16}, 4);
  EXPECT_TRUE(reads_only_node(at({9, 13, 17}), n, Filter::tricubic));
  EXPECT_FALSE(reads_only_node(at({10, 13, 17}), n, Filter::tricubic)); // x tap at 12
  EXPECT_FALSE(reads_only_node(at({9, 14, 17}), n, Filter::tricubic));  // y tap at 16
  EXPECT_FALSE(reads_only_node(at({9, 13, 18}), n, Filter::tricubic));  // z tap at 20
  EXPECT_FALSE(reads_only_node(at({8, 13, 17}), n, Filter::tricubic));  // x tap at 7
}

// A one-voxel node never holds a trilinear cell; a point outside the
// volume is never "inside a node" (it reads 0, not the node's value).
TEST(ExactInsideRule, OneVoxelNodesAndPointsOutsideTheVolume) {
  const HeldNode one = node_at({5, 5, 5}, 1);
  EXPECT_FALSE(reads_only_node(at({5, 5, 5}), one, Filter::trilinear));
  EXPECT_TRUE(reads_only_node(at({5, 5, 5}), one, Filter::nearest));
  SamplePoint out = at({5, 5, 5});
  out.inside = false;
  EXPECT_FALSE(reads_only_node(out, one, Filter::nearest));
}
