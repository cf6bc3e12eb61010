// Octree nodes as the PEs of every machine model hold and sample them
// (the node-sampling rule is in simd/octree_variants.hpp), and the octree
// settings of a variant. Pure: no machine model.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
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
// from another PE, whether the classified voxels around it that sampling
// needs came with it. Those voxels are the classified volume's, cut out by
// the donor: the host reads them from the volume (sample_region) instead
// of keeping a copy per moved node (1 GB for brain256 on 16K PEs).
// 28 bytes: a frame holds one a node (6.9 million for brain256 at
// threshold 0 on 16384 PEs), and MIMD variant 0 one a voxel.
struct HeldNode {
  OctreeNode node;
  std::array<int32_t, 3> origin; // global (a volume side is at most 2^31 - 1)
  bool carries_region = false;   // (size + 2 margin)^3 voxels around it came with it; false for the PE's own nodes
  int8_t margin = 1;             // voxels of the region beyond each face (region_margin)
  std::array<int64_t, 3> origin64() const { return {origin[0], origin[1], origin[2]}; }
};
// How far beyond a node's faces its samples read: 1 voxel (the paper: "the
// re-sample points are guaranteed to be within 1 voxel distance from the
// given octree node"), plus the filter's reach (tricubic: 1 more).
inline int8_t region_margin(Filter f) { return static_cast<int8_t>(1 + filter_reach(f)); }
// PE pe's octree nodes as it holds them (origins made global).
std::vector<HeldNode> held_nodes(const std::vector<OctreeNode>& nodes, const Layout& L, uint32_t pe);
// Bytes of the voxels that travel with a moved node (1 byte a voxel).
uint32_t region_bytes_raw(const OctreeNode& n, Filter f);
// The voxels around a node go with it (its owner's halo'd block holds
// them): sets h.carries_region, and h.margin to the filter's.
void carry_region(HeldNode& h, Filter f);
// The node's sample point: its centre c_n goes to screen space and is rounded,
// s_n = round(R (c_n - c) + c), and the node is sampled at s_n's
// backward-mapped point R^T (s_n - c) + c (simd/octree_variants.hpp).
SamplePoint node_sample_point(const Layout& L, const Mat3& R, const Vec3& ctr, const HeldNode& hn, Filter f);
// The same, except that a node of one voxel q is sampled where variant 0
// samples q: at the reconstruction point of its own destination P(q)
// (`ss_of_voxel`, the assignment), so that it gets variant 0's value.
SamplePoint node_sample_point(const Layout& L, const Mat3& R, const Vec3& ctr, const std::vector<uint32_t>& ss_of_voxel,
                              const HeldNode& hn, Filter f);

// Exact node sampling ([render] node_sampling = "exact"): every destination
// point of a node gets its own value.
//
// The sample point of the destination of the node's v-th voxel.
SamplePoint node_voxel_sample_point(const Layout& L, const Mat3& R, const Vec3& ctr,
                                    const std::vector<uint32_t>& ss_of_voxel, const HeldNode& hn, uint32_t v,
                                    Filter f);
// Whether every voxel the sample at `sp` reads (its filter's taps)
// lies inside the node: its value is then the node's, without
// interpolation (the paper: "we do not need to interpolate").
bool reads_only_node(const SamplePoint& sp, const HeldNode& hn, Filter f);
// Whether the voxels a moved node carries hold every voxel `sp` reads
// (corners beyond the volume read 0 and need nothing).
bool region_holds(const HeldNode& hn, const SamplePoint& sp, Filter f, const Dims& vol);
// The node's value as sampling uses it: the classified value of its first
// voxel (every voxel of a node has the node's 1-byte value; on 8-bit
// volumes they are all this value).
Voxel2 node_value(const Classified& c, const HeldNode& hn);
// The same from the PE blocks (classified volume freed): a voxel's pair is
// read from the block of the PE that owns it, whose own voxels are the
// classified volume's bit for bit (a halo changed in transit is never its
// own voxels).
Voxel2 node_value(const PeBlocks& blk, const Layout& L, const HeldNode& hn);
// One flag per voxel of PE pe's block: 1 where removing the voxel would
// lose a sample, because its destination's reconstruction reads a voxel of
// non-zero opacity. Empty-space removal keeps flagged voxels under exact
// sampling (OctreeOptions::keep).
std::vector<uint8_t> exact_keep_flags(const Layout& L, const Classified& c, const Mat3& R, const Vec3& ctr,
                                      const std::vector<uint32_t>& ss_of_voxel, uint32_t pe, Filter f);

// [render] node_order = "size": a PE's nodes by decreasing size (the
// paper's "sort the array of nodes in decreasing size of its region for
// each processor so that the idling time is decreased"); ties keep their
// order, so the result is deterministic.
void order_by_size(std::vector<HeldNode>& nodes);

// Its sample from the voxels it carries (a moved node): the classified
// volume's inside the region and the volume, 0 elsewhere.
Voxel2 sample_region(const Classified& c, const HeldNode& hn, const SamplePoint& sp, Filter f);
// The same from the PE blocks, as node_value(blk, L, hn) reads them.
Voxel2 sample_region(const PeBlocks& blk, const Layout& L, const HeldNode& hn, const SamplePoint& sp, Filter f);
// Asks the cache for the assignment's entry that node_sample_point(L, R,
// ctr, ss_of_voxel, hn, f) will read (a one-voxel node's); a hint only.
void prefetch_node_point(const Layout& L, const std::vector<uint32_t>& ss_of_voxel, const HeldNode& hn);
// Asks the cache for the rows of the PE blocks that sample_region(blk, L,
// hn, sp, f) will read (its taps' rows in the block that owns its first
// tap), so that a loop over many PEs' samples waits for several at once.
// Reads nothing; a hint only.
void prefetch_region(const PeBlocks& blk, const Layout& L, const SamplePoint& sp, Filter f);
// Global coordinates of the node's v-th voxel, x fastest.
std::array<uint32_t, 3> node_voxel(const HeldNode& hn, uint32_t v);

// The voxel values as the octree stores them: round and clamp to 0..255.
std::vector<uint8_t> quantise_block(const Volume& vol, const Layout& L, uint32_t pe);

// The octrees of a run's frames, built once: every PE's nodes for one
// volume, layout and octree setting (condensation, empty-space removal,
// threshold), which is all a PE's octree depends on (the view does not
// enter it). A frame takes the octrees of its setting from the store and
// builds its own when the store has none (or when exact node sampling
// keeps voxels by view).
class OctreeStore {
public:
  // Builds the octrees of `v` at `threshold`, unless the store holds them.
  // `vol` must outlive the store and not change (find() knows the volume
  // by its address).
  void add(const Volume& vol, const Layout& L, const OctreeVariant& v, double threshold);
  // PE p's nodes at [p], or nullptr when the store has no such octrees.
  const std::vector<std::vector<OctreeNode>>* find(const Volume& vol, const Layout& L, const OctreeVariant& v,
                                                   double threshold) const;

private:
  struct Built {
    const Volume* vol;
    Dims dims, blocks, sub;
    uint32_t rows, cols, tiles_x, tiles_y;
    Condensation condensation;
    bool remove_empty;
    double threshold;
    std::vector<std::vector<OctreeNode>> nodes;
  };
  const Built* match(const Volume& vol, const Layout& L, const OctreeVariant& v, double threshold) const;
  std::deque<Built> built_; // a deque: what find() handed out stays put when add() adds
};

// The octree options of setting v at `threshold` (no kept voxels).
OctreeOptions octree_options(const OctreeVariant& v, double threshold);
// PE pe's octree of setting v at `threshold`.
std::vector<OctreeNode> pe_octree(const Volume& vol, const Layout& L, uint32_t pe, const OctreeVariant& v,
                                  double threshold);

} // namespace pwsim
