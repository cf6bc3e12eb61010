// A layout's index arithmetic for the loops that run once per voxel a
// frame (the VP order, the sampling ahead of the lock-step): the numbers of
// lattice_point and Layout's pe_of_point / slot_of_point, with each
// division by a dimension done as a multiplication and shift (libdivide;
// exact for every 32-bit numerator). Each of those takes seven divisions
// by values known only at run time otherwise.
#pragma once

#include <array>
#include <cstdint>
#include <stdexcept>

#include <libdivide.h>

#include "layout.hpp"

namespace pwsim {

class LayoutIndex {
public:
  // std::invalid_argument for a layout with a zero dimension (none can run).
  explicit LayoutIndex(const Layout& L)
      : L_(L), nx_(nonzero(L.vol[0])), ny_(nonzero(L.vol[1])), sx_(nonzero(L.sub[0])), sy_(nonzero(L.sub[1])),
        sz_(nonzero(L.sub[2])), tiles_(nonzero(L.tiles_x)) {}

  // lattice_point(L.vol, s).
  std::array<uint32_t, 3> lattice_point(uint32_t s) const {
    const uint32_t row = s / nx_; // s = (z * ny + y) * nx + x
    const uint32_t z = row / ny_;
    return {s - row * L_.vol[0], row - z * L_.vol[1], z};
  }
  // L.pe_of_point(q) and L.slot_of_point(q).
  uint32_t pe_of_point(const std::array<uint32_t, 3>& q) const {
    const uint32_t bz = q[2] / sz_, tile = bz / tiles_;
    return L_.grid.pe(q[1] / sy_ + L_.blocks[1] * tile, q[0] / sx_ + L_.blocks[0] * (bz - tile * L_.tiles_x));
  }
  uint32_t slot_of_point(const std::array<uint32_t, 3>& q) const {
    const uint32_t x = q[0] - (q[0] / sx_) * L_.sub[0], y = q[1] - (q[1] / sy_) * L_.sub[1],
                   z = q[2] - (q[2] / sz_) * L_.sub[2];
    return (z * L_.sub[1] + y) * L_.sub[0] + x;
  }

private:
  static uint32_t nonzero(uint32_t d) {
    if (d == 0)
      throw std::invalid_argument("LayoutIndex: a layout with a zero dimension");
    return d;
  }
  Layout L_; // a copy: a temporary layout leaves nothing dangling
  libdivide::divider<uint32_t> nx_, ny_, sx_, sy_, sz_, tiles_;
};

} // namespace pwsim
