// Variant 0, the paper's base permutation warping, as an actor program on
// the machine model (algorithm.md "Base algorithm"). Call from the
// controller actor (Simulation::run).
//
// Pre-processing (reported apart, like the paper's set-up): classification
// (and shading), then a halo exchange: each PE fetches `halo` voxels of its
// neighbours' classified data around its block, over the X-net in x and y
// (the diagonal corners come with the second phase) and over the router in
// z. Frame, rotation: for every virtual processor (voxel q) in lock-step,
// the assigned screen-space point s (geometry.hpp), its backward-mapped
// point p, the 8 (or 1, nearest) lattice neighbours of p from the halo'd
// block or, where the halo does not reach, by router fetch from their
// owner, the sample, and a router send of (intensity, opacity, slot) to the
// PE that owns s. Frame, compositing: each PE composites its block's
// columns front to back, then a binary tree over the z-blocks combines the
// segments in ray order over the router. The image is read from the tree's
// roots: it is made of the values that crossed the simulated networks.
#pragma once

#include <string>

#include "classify.hpp"
#include "image.hpp"
#include "layout.hpp"
#include "machine.hpp"

namespace pwsim {

struct FrameOptions {
  std::string filter = "trilinear";
  uint32_t halo = 3;
  // VP visiting order: "natural" (slot order, x fastest) or "coloured"
  // (step_schedule.hpp: every step a permutation of the PEs).
  std::string schedule = "coloured";
  bool shading = false;   // charge the shading cycles in pre-processing
  uint32_t lights = 0;
};

struct FrameResult {
  Image image;
  double preprocessing_s = 0, rotation_s = 0, compositing_s = 0;
  uint32_t halo_used = 0;
  OpCounters sample_sends;        // the sends of resampled values
  uint64_t ideal_send_passes = 0; // conflict-free lower bound of the same sends
  double congestion = 0;          // extra send time over the conflict-free schedule
  uint64_t remote_fetches = 0;    // neighbour values fetched beyond the halo
  uint64_t paired_voxels = 0;     // assignment: leftover voxels paired with orphan points
  uint64_t pe_memory_bytes = 0;   // per PE, the largest
  std::vector<uint64_t> collisions_per_step;
  std::string schedule; // the VP order used
  uint64_t step_destination_conflicts = 0; // messages beyond the first to one PE in one step
};

FrameResult render_variant0(Machine& m, const Layout& layout, const Classified& c, const Vec3& view_deg,
                            const FrameOptions& opt);

} // namespace pwsim
