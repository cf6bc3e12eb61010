// Permutation warping on a MIMD machine (mimd_machine.hpp): the paper's
// variants as one actor program per PE, without lock-step (docs/design.md,
// "On a MIMD machine").
//
// Each PE owns one block of the volume and the same block of screen space
// (the PE index is the block index, x fastest: make_mimd_layout). A frame:
//  1. classify its block, exchange a halo with its 6 face neighbours in
//     three phases (x, then y carrying the x halo, then z), build its work
//     list: every voxel (variant 0) or its linear-octree nodes (1-5, dynamic);
//  2. static balancing (variants 2, 3, 5; reported apart from the frame, as
//     in the paper): an all-gather of node counts by recursive doubling, then
//     every PE above ceil(total / PEs) sends its excess nodes, with the voxels
//     around them, to PEs below it, matched in PE order (the plan:
//     core/mimd_balance_plan.hpp, the same on every PE). With
//     balance_by_work the load is the cycles the rotation will charge for
//     the nodes instead of their number (whole nodes move: the donor sends
//     its last nodes while that comes nearer the planned amount);
//  3. rotation: the PE takes work from its own list (own_chunk items per
//     local fetch-and-increment), samples each item (variant 0 at its
//     assigned screen point, a node by the octree rule of octree_variants.hpp)
//     and appends one record per voxel to a buffer per destination PE, sent
//     as one message when it holds flush_records. With `dynamic`, a PE whose
//     list is empty steals: a remote fetch-and-add on a random victim's tail
//     counter reserves up to steal_chunk items (half of what it has left),
//     a remote get brings them with their voxels; after steal_attempts
//     failed probes in a row it stops;
//  4. the PEs flush their buffers, wait for their sends and meet at a
//     barrier (puts are then all delivered); compositing: local columns,
//     then a binary tree over the z-blocks, as the SIMD variants.
// The image equals the SIMD variant's with the same sampling rule.
#pragma once

#include <optional>
#include <vector>

#include "classify.hpp"
#include "frame.hpp"
#include "layout.hpp"
#include "octree_nodes.hpp"
#include "simulation.hpp"
#include "volume.hpp"

namespace pwsim {

struct MimdOptions {
  uint32_t flush_records = 256; // a destination's buffer is sent when it holds this many samples
  uint32_t own_chunk = 8;       // items a PE takes from its own list per local fetch-and-increment
  uint32_t steal_chunk = 16;    // most items one steal takes
  uint32_t steal_attempts = 16; // consecutive failed probes before a thief stops
  uint64_t seed = 1;            // victim choice (SplitMix64 of seed and the PE)
  bool balance_by_work = false; // static: balance the rotation's cycles, not node counts (the paper's)
};

struct MimdReport {
  bool octree = false;
  OctreeReport nodes;                     // counts and per-PE lists (octree variants)
  uint64_t items_total = 0;               // voxels (variant 0) or nodes
  uint64_t steals = 0, failed_probes = 0, items_stolen = 0, steal_bytes = 0;
  uint64_t sample_messages = 0, sample_bytes = 0, sample_records = 0;
  uint64_t halo_messages = 0, halo_bytes = 0;
  uint64_t balance_messages = 0, balance_bytes = 0, nodes_moved = 0;
  uint64_t remote_fetches = 0;
  // Pre-compositing (FrameResult::precomposite has the segment counts):
  // the messages and bytes of the segments, and those the same samples
  // would have taken as records buffered by flush_records (the plain
  // variant's sends, geometric zeros included).
  uint64_t segment_messages = 0, segment_bytes = 0;
  uint64_t messages_without = 0, bytes_without = 0, records_without = 0;
  double static_balance_s = 0;
  std::vector<double> rotation_busy_s;   // per PE: compute during the rotation
  std::vector<double> rotation_done_s;   // per PE: when its rotation work ended, from the frame's start
  std::vector<uint32_t> items_done;      // per PE
  double busy_max_s = 0, busy_mean_s = 0;
  double done_min_s = 0, done_max_s = 0;
  uint64_t seed = 0;
};

// The MIMD block grid. Torus: (pes_per_node x torus x, torus y, torus z)
// blocks, block (bx, by, bz) on PE bx + Bx (by + By bz), so the PEs of a
// node are x neighbours and the torus neighbours are the block neighbours.
// Fat tree: the most cubic grid of the (power-of-two) PE count, numbered
// the same way. The volume's dims must be divisible by the grid
// (InputError otherwise).
Layout make_mimd_layout(const PlatformSpec& spec, const Dims& vol);

// The frame's samples in a PE's memory besides its block: the records of
// its screen block (a slot each); with pre-compositing, the samples a PE
// keeps until it composites them (one block's voxels: balancing and
// stealing may move some) and the segments it receives (at most a record a
// slot).
uint64_t mimd_pending_bytes(const FrameOptions& opt, const Layout& layout, int64_t halo);

// Runs the frame (Simulation::run_mimd). `variant` nullopt = variant 0.
FrameResult render_mimd(Simulation& sim, const FrameScene& scene, const std::optional<OctreeVariant>& variant,
                        const MimdOptions& mimd_options, MimdReport* report);

} // namespace pwsim
