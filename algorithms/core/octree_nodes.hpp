// Octree nodes as the PEs of every machine model hold and sample them
// (the node-sampling rule is in simd/octree_variants.hpp), and the octree
// settings of a variant. Pure: no machine model.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "classify.hpp"
#include "geometry.hpp"
#include "layout.hpp"
#include "octree.hpp"
#include "sampling.hpp"
#include "volume.hpp"

namespace pwsim {

enum class Balancing { none, static_slack, dynamic };

struct OctreeVariant {
  std::string name;
  Condensation condensation;
  bool remove_empty;
  Balancing balancing;
};

// A node as a PE holds it: where it lives in the volume, and, when it came
// from another PE, the classified voxels around it that sampling needs.
struct HeldNode {
  OctreeNode node;
  std::array<int64_t, 3> origin; // global
  std::vector<Voxel2> region;    // (size + 2)^3 around the node; empty for a node of the PE's own block
};
// Bytes of the voxels that travel with a moved node (1 byte a voxel).
uint32_t region_bytes_raw(const OctreeNode& n);
// The voxels around a node, read from the classified volume (its owner's halo'd block holds them).
std::vector<Voxel2> cut_region(const Classified& c, const HeldNode& h);
// The node's sample point (the rule at the top of this file).
SamplePoint node_sample_point(const Layout& L, const Mat3& R, const Vec3& ctr, const HeldNode& hn, bool nearest);
// Its sample from the voxels it carries (a moved node).
Voxel2 sample_region(const HeldNode& hn, const SamplePoint& sp, bool nearest);
// Global coordinates of the node's v-th voxel, x fastest.
std::array<uint32_t, 3> node_voxel(const HeldNode& hn, uint32_t v);

// The voxel values as the octree stores them: round and clamp to 0..255.
std::vector<uint8_t> quantise_block(const Volume& vol, const Layout& L, uint32_t pe);

} // namespace pwsim
