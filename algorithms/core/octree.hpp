// Linear octrees of a PE's sub-volume (paper, section 4; Gargantini 1982).
//
// A node is a cube of 2^k voxels of one value, aligned in the block's
// padded cube of side 2^L (L <= 8). Its code has 4 bits per level, the top
// level in the highest nibble used: the octant digit 0-7 (bit 0 x, bit 1 y,
// bit 2 z) for the levels above the node and the "don't care" digit 8 for
// the k levels below it; 32 bits hold 8 levels, a sub-volume of up to
// 256^3. With the code go 1 byte of voxel value and the origin-and-size
// record the paper keeps for speed (3 origin bytes, 1 size byte): 9 bytes.
//
// Condensation merges 8 siblings of one value into their parent: none
// (every voxel a node), one level (nodes of up to 2^3 voxels), full (up to
// the whole block). The largest aligned uniform cubes are found top-down,
// which is the same as merging siblings bottom-up. Empty removal drops
// nodes whose value is <= the threshold. A block that is not a cube of a
// power of two is padded: padded voxels are never part of a node.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace pwsim {

enum class Condensation { none, one_level, full };

struct OctreeNode {
  uint32_t code = 0;
  uint8_t value = 0;
  std::array<uint8_t, 3> origin{}; // in the block, voxels
  uint8_t size = 1;                // edge, voxels (a power of two)
  uint32_t voxels() const { return uint32_t{size} * size * size; }
};
inline constexpr uint32_t octree_node_bytes = 9; // code 4 + value 1 + origin 3 + size 1

struct OctreeOptions {
  Condensation condensation = Condensation::none;
  bool remove_empty = false;
  double threshold = 0; // a node whose value is <= threshold is empty
  // If set (one flag per voxel of the block, x fastest): a voxel whose flag
  // is 1 is never empty, whatever its value (exact node sampling keeps the
  // voxels a reconstruction reads). Voxels of different flags never share a
  // node.
  const std::vector<uint8_t>* keep = nullptr;
};

// values: the block's voxels, x fastest, dims sub (each 1..256).
std::vector<OctreeNode> build_octree(const std::vector<uint8_t>& values, const std::array<uint32_t, 3>& sub,
                                     const OctreeOptions& opt);

// Levels of the padded cube, and the digits of a code (for tests).
uint32_t octree_levels(const std::array<uint32_t, 3>& sub);
std::vector<uint8_t> code_digits(uint32_t code, uint32_t levels);

} // namespace pwsim
