// Compositing kernels with no machine in them: one PE's columns front to
// back, front-over-back of two partial columns, the image from the root
// PEs, and the pre-compositing record and its report.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "image.hpp"
#include "layout.hpp"
#include "sampling.hpp"

namespace pwsim {

// Partial composite of a column: intensity and opacity, premultiplied.
struct ColumnCA {
  float c, a;
};
// One PE's columns composited front to back from its samples by slot
// (early termination as composite_frame); *composited = samples used.
std::vector<ColumnCA> composite_columns(const Layout& L, const std::vector<SampleRecord>& ss, double termination,
                                        uint64_t* composited);
// The same from the samples' values alone (variant 0 keeps no slot: a
// sample's slot is its place).
std::vector<ColumnCA> composite_columns(const Layout& L, std::span<const Voxel2> ss, double termination,
                                        uint64_t* composited);
// front = front over back, column by column (a terminated front stays).
void combine_columns(std::span<ColumnCA> front, std::span<const ColumnCA> back, double termination);
// The image from the columns of the z = 0 blocks' PEs.
Image image_from_roots(const Layout& L, const std::vector<std::vector<ColumnCA>>& col);
// Pre-compositing (paper, Figure 4.3): instead of one send per sample, each
// PE groups its samples by destination PE and screen-space column, splits
// each group into runs of consecutive z, composites every run front to back
// and sends one (C, A) per run ("ray segment"); the receiver composites the
// segments of each column in z order. Exact up to rounding: runs of one
// column are disjoint and composited in ray order.
struct PendingSample {
  uint32_t dst_pe;
  uint32_t slot;
  Voxel2 value;
};
struct PrecompositeReport {
  uint64_t sends = 0;         // segments sent
  uint64_t sends_without = 0; // samples, one send each without pre-compositing
  uint32_t max_pieces = 0;    // m: destination PEs of the PE with the most
  double mean_pieces = 0;
  uint64_t worst_pe = 0;             // the PE with the most pieces
  uint64_t worst_saved = 0;          // its sends saved
  int64_t worst_formula = 0;         // n^3 - m n^2 for it (n^3 = its samples, n^2 = a block face)
  uint64_t max_sends_per_pe = 0, max_sends_without_per_pe = 0;
  double local_compositing_s = 0;    // simulated, before the sends
  double merge_s = 0;                // simulated, at the receivers
  std::vector<uint32_t> pieces_per_pe, sends_per_pe, sends_without_per_pe;
};
} // namespace pwsim
