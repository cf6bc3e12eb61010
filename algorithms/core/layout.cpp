#include "layout.hpp"

#include <bit>

#include "errors.hpp"

namespace pwsim {

Layout make_layout(const PeGrid& topo, const Dims& vol) {
  const uint32_t pes = topo.pe_count();
  if (!std::has_single_bit(topo.rows) || !std::has_single_bit(topo.cols))
    throw InputError("the volume layout needs a PE grid whose sides are powers of two");
  // Bz = 2^floor(k/3) for P = 2^k; the z-layers of blocks are tiled over
  // the grid as tiles_x x tiles_y, tiles_x >= tiles_y.
  const uint32_t k = static_cast<uint32_t>(std::countr_zero(pes));
  const uint32_t bz = 1u << (k / 3);
  const uint32_t tz = static_cast<uint32_t>(std::countr_zero(bz));
  uint32_t tiles_x = 1u << ((tz + 1) / 2), tiles_y = bz / tiles_x;
  if (tiles_x > topo.cols || tiles_y > topo.rows) {
    tiles_x = std::min(bz, topo.cols);
    tiles_y = bz / tiles_x;
  }
  Layout l;
  l.grid = topo;
  l.vol = vol;
  l.tiles_x = tiles_x;
  l.tiles_y = tiles_y;
  l.blocks = {topo.cols / tiles_x, topo.rows / tiles_y, bz};
  for (int i = 0; i < 3; ++i) {
    // Padding: sub rounded up; the last blocks along an axis may hold fewer
    // voxels, or none (their PEs then own only padding).
    l.sub[i] = (vol[i] + l.blocks[i] - 1) / l.blocks[i];
  }
  return l;
}

} // namespace pwsim
