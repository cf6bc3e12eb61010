// The rendering kernels' cycle costs, per PE: one list, read by the
// platform parameter table (platform_spec.cpp, `pwsim platform
// --list-params`) and by KernelCosts, the typed struct a frame reads once.
// A misspelt cost name is a compile error, not a run-time look-up failure.
// Adding a cost: one X(...) line here, its value in platforms/gen_platforms.py.
#pragma once

#include <cstdint>

#include "filter.hpp"

namespace pwsim {

class PlatformSpec;

// X(name, meaning): the platform property is "cycles_" #name, a real number of cycles.
#define PWSIM_KERNEL_COSTS(X)                                                                        \
  X(vp_loop_iteration, "one virtual-processor loop iteration, per PE")                               \
  X(transform, "one 3-D point transform, per PE")                                                    \
  X(trilinear_sample, "one trilinear sample of opacity and intensity (7 lerps each), per PE")        \
  X(nearest_sample, "one nearest-neighbour sample, per PE")                                          \
  X(tricubic_sample, "one tricubic (cubic B-spline, 64 taps) sample of opacity and intensity, per PE")  \
  X(classify, "classification of one voxel, per PE")                                                 \
  X(shade, "shading of one voxel per light (gradient, Lambert), per PE")                             \
  X(quantise_normal, "table shading: one voxel's gradient and quantised normal index, per PE")        \
  X(shade_table_entry, "table shading: one lighting-table entry per light, per frame, per PE")        \
  X(shade_lookup, "table shading: one filter tap's normal index and table look-up, per PE")          \
  X(composite, "one over-operator step, per PE")                                                     \
  X(octree_node_visit, "one linear-octree node visit, per PE")                                       \
  X(memory_word, "one 32-bit PE memory access")

// The MIMD machine's own kernel costs (absent from SIMD platforms: 0 there).
#define PWSIM_MIMD_KERNEL_COSTS(X) X(atomic_local, "fetch-and-increment on the PE's own work counter")

struct KernelCosts {
#define PWSIM_COST_FIELD(name, meaning) uint64_t name = 0;
  PWSIM_KERNEL_COSTS(PWSIM_COST_FIELD)
  PWSIM_MIMD_KERNEL_COSTS(PWSIM_COST_FIELD)
#undef PWSIM_COST_FIELD

  // Every cost of the platform, each rounded to whole cycles.
  static KernelCosts from(const PlatformSpec& spec);
  // The cost of one sample with the given filter; with table shading
  // ([shading] mode = "table") each tap also looks its normal up in the
  // frame's lighting table.
  uint64_t sample(Filter f, bool table_shading = false) const {
    const uint64_t base = f == Filter::nearest ? nearest_sample : f == Filter::trilinear ? trilinear_sample : tricubic_sample;
    return base + (table_shading ? uint64_t(tap_count(f)) * shade_lookup : 0);
  }
};

} // namespace pwsim
