// What every variant takes and gives back for one frame.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "image.hpp"
#include "kernels.hpp"
#include "stats.hpp"

namespace pwsim {

struct FrameOptions {
  std::string filter = "trilinear";
  uint32_t halo = 3;
  // VP order for variant 0: "natural" (slot order, x fastest) or
  // "coloured" (step_schedule.hpp: every step a permutation of the PEs).
  std::string schedule = "coloured";
  bool shading = false; // charge the shading cycles in pre-processing
  bool precomposite = false;
  double early_termination = 1.0; // opacity at which a ray stops compositing; 1 = off // composite locally per destination and column, send ray segments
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
  std::string schedule;                    // the VP order used
  uint64_t step_destination_conflicts = 0; // messages beyond the first to one PE in one step
  bool precomposited = false;
  PrecompositeReport precomposite;
  uint64_t precomposite_geometric_zeros = 0; // samples outside the volume by geometry, not sent
};

} // namespace pwsim
