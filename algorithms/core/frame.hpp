// What every variant takes and gives back for one frame.
#pragma once

#include <algorithm>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "compositing.hpp"
#include "filter.hpp"
#include "geometry.hpp"
#include "image.hpp"
#include "layout.hpp"

namespace pwsim {

// The phases of a frame, as the report's time_s names them and a timeline
// tags the machine's operations (Machine::set_phase).
namespace phase {
inline constexpr const char* preprocessing = "preprocessing";
inline constexpr const char* load_balancing = "load_balancing"; // static balancing, apart from the frame
inline constexpr const char* rotation = "rotation";             // dynamic balancing included
inline constexpr const char* compositing = "compositing";
} // namespace phase

// Progress of a frame's rotation, (steps done, steps in all), for a
// progress line; the programs call it, it changes nothing they compute.
using FrameProgress = std::function<void(uint64_t, uint64_t)>;

// The sends of resampled values, as a frame counts them.
struct SendCounts {
  uint64_t messages = 0, bytes = 0, passes = 0;
};

// How a frame runs, made from the scene and the variant's registry row
// (frame_options in run/render.cpp).
struct FrameOptions {
  Filter filter = Filter::trilinear;
  // Voxels of neighbour data each PE receives, plus the filter's reach
  // (frame_halo); capped at the smallest sub-volume side.
  uint32_t halo = 3;
  // VP order of SIMD variant 0: "natural" (slot order, x fastest) or
  // "coloured" (step_schedule.hpp: every step a permutation of the PEs).
  // The octree variants and the MIMD programs have their own order.
  std::string schedule = "coloured";
  // Charge the shading cycles (the shaded intensities themselves are
  // computed by classify, before the frame): "pre" in pre-processing;
  // "table" (table_shading) the normal quantisation in pre-processing, the
  // lighting table every frame and a look-up per sample tap.
  bool shading = false;
  bool table_shading = false;
  uint32_t shading_table_entries = 0; // table shading: entries of the lighting table
  // SIMD only: composite locally per destination PE and column, send ray
  // segments (a MIMD program refuses it).
  bool precomposite = false;
  double early_termination = 1.0; // opacity at which a ray stops compositing; 1 = off
  uint32_t lights = 0;            // lights of the scene's [shading]: shading cycles are per light (at least 1)
  bool exact_node_sampling = false; // [render] node_sampling = "exact"
  bool nodes_by_size = false;       // [render] node_order = "size": a PE visits its largest nodes first
  // [render] surrounding_voxels = "fetched": a moved node carries no voxels
  // (the paper's "simple extension": what a sample needs beyond the PE's
  // halo'd block is fetched from the PEs holding it); "stored" (false): it
  // carries the (size + 2)^3 voxels around it.
  bool fetch_surrounding = false;
  // Static balancing by predicted cost (--balance-by work) instead of node
  // count: the paper's "analytical model of communication time and
  // re-sampling" (simd/octree_variants.hpp).
  bool balance_by_work = false;
  // Host threads the frame may use (variant 0: the VP-order colouring
  // splits independent halves at once, the sampling ahead of the lock-step
  // takes a range of PEs a thread); the frame's numbers do not depend on it.
  unsigned host_threads = 1;
  FrameProgress progress; // empty: none
  // Called once the frame reads the classified volume no more (variant 0:
  // its blocks made, the halo exchanged, its PE memory checked); empty:
  // not at all. The driver frees the classified volume there when nothing
  // after the frame reads it. The octree variants: their blocks made, their
  // octrees built (moved nodes then read their voxels from the blocks).
  std::function<void()> classified_read;
  // Called once the frame reads the volume's voxels no more (the octree
  // variants: their octrees built); empty: not at all. The driver frees
  // the voxels there (dims, source and resampling stay for the report).
  std::function<void()> volume_read;
};

struct Volume;     // volume.hpp
struct Classified; // classify.hpp

// What every frame program renders, whatever its family and variant: the
// layout of the volume over the PEs, the volume and its classification,
// the view, how the frame runs, and the empty-voxel threshold.
struct FrameScene {
  const Layout& layout;
  const Volume& volume;
  const Classified& classified;
  Vec3 view_deg;
  FrameOptions options;
  double threshold = 0;
};

// Exact node sampling: how the destination points of the nodes were
// sampled, beside the paper's estimate of the fetches' cost, 4 x epsilon x c.
struct ExactSamplingReport {
  uint64_t points_without_interpolation = 0; // every voxel read lies in the node: the node's value
  uint64_t points_interpolated = 0;          // trilinear over the surrounding voxels
  uint64_t points_fetching = 0;              // of those, points with a voxel fetched from another PE
  uint64_t voxels_fetched = 0;
  uint64_t fetch_operations = 0;             // router fetch operations (one per corner index and step)
  double fetch_s = 0;                        // their simulated time
  uint64_t epsilon = 0;                      // most points of one PE not within their node
  double c_s = 0;                            // mean time of one fetch operation
  double estimate_4_epsilon_c_s = 0;
  uint64_t nodes_threshold_rule = 0;         // nodes had empty removal used the threshold alone
};

// The halo a frame uses: the scene's plus the filter's reach (the tricubic
// filter reads one voxel further on each side), at most the sub-volume's
// smallest side.
inline int64_t frame_halo(const FrameOptions& o, const Layout& l) {
  return std::min<int64_t>(int64_t{o.halo} + filter_reach(o.filter), std::min({l.sub[0], l.sub[1], l.sub[2]}));
}
// For a memory refusal: the filter and the halo it took.
inline std::string filter_and_halo(const FrameOptions& o, int64_t halo) {
  return " (" + filter_name(o.filter) + " filter, halo " + std::to_string(halo) + ")";
}
// The PE memory table shading adds: the lighting table (a float32 an entry)
// and a 16-bit normal index a voxel of the halo'd block.
inline uint64_t shading_memory(const FrameOptions& o, const Layout& l, int64_t halo) {
  if (!o.table_shading)
    return 0;
  const uint64_t block = uint64_t(l.sub[0] + 2 * halo) * (l.sub[1] + 2 * halo) * (l.sub[2] + 2 * halo);
  return uint64_t{o.shading_table_entries} * 4 + block * 2;
}

struct FrameResult {
  Image image;
  double preprocessing_s = 0, rotation_s = 0, compositing_s = 0;
  uint32_t halo_used = 0;
  SendCounts sample_sends;        // the sends of resampled values
  uint64_t ideal_send_passes = 0; // conflict-free lower bound of the same sends
  double congestion = 0;          // extra send time over the conflict-free schedule
  uint64_t remote_fetches = 0;    // neighbour values fetched beyond the halo
  uint64_t paired_voxels = 0;     // assignment: leftover voxels paired with orphan points
  uint64_t pe_memory_bytes = 0;   // per PE, the largest
  std::vector<uint64_t> collisions_per_step;
  std::string schedule;                    // the VP order used
  uint64_t step_destination_conflicts = 0; // messages beyond the first to one PE in one step
  bool precomposited = false;
  PrecompositeReport precomposite;
  uint64_t precomposite_geometric_zeros = 0; // samples outside the volume by geometry, not sent
};

struct BalanceOptions {
  uint32_t slack = 4;       // static: nodes moved per step while the difference exceeds it
  uint32_t dynamic_n = 2;   // dynamic: nodes asked for
  bool passes = false;      // static: [render] static_balancing = "passes" (one round of router passes)
};

struct BalanceReport {
  uint64_t nodes_moved = 0;
  uint64_t bytes = 0;
  uint64_t transfers = 0;  // router sends (static) or X-net shifts with data (dynamic)
  uint64_t iterations = 0; // static: max/min rounds (passes: its one round)
  uint64_t passes = 0;     // static, static_balancing = "passes": the router passes of its transfers
  bool by_work = false;     // static: balanced by predicted cost, not node count
  uint64_t collisions = 0;
  double time_s = 0;
};

struct OctreeReport {
  uint64_t nodes_total = 0;
  uint32_t max_per_pe_before = 0, max_per_pe_after = 0;
  std::vector<uint32_t> nodes_per_pe_before, nodes_per_pe_after;
  uint32_t largest_node_voxels = 0;
  uint64_t octree_bytes_max = 0; // per PE: nodes + carried voxels
  BalanceReport balance;
  bool exact = false;
  ExactSamplingReport exact_sampling;
};

} // namespace pwsim
