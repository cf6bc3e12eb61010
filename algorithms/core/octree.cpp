#include "octree.hpp"

#include <algorithm>
#include <stdexcept>

namespace pwsim {

uint32_t octree_levels(const std::array<uint32_t, 3>& sub) {
  const uint32_t side = std::max({sub[0], sub[1], sub[2]});
  uint32_t l = 0;
  while ((1u << l) < side)
    ++l;
  if (l > 8)
    throw std::invalid_argument("octree: a sub-volume side above 256 does not fit 32-bit codes");
  return l;
}

std::vector<uint8_t> code_digits(uint32_t code, uint32_t levels) {
  std::vector<uint8_t> d(levels);
  for (uint32_t i = 0; i < levels; ++i)
    d[i] = static_cast<uint8_t>((code >> (4 * (levels - 1 - i))) & 0xF);
  return d;
}

namespace {

struct Builder {
  const std::vector<uint8_t>& v;
  std::array<uint32_t, 3> sub;
  uint32_t levels;
  uint32_t max_size;
  const OctreeOptions& opt;
  std::vector<OctreeNode> out;

  bool present(uint32_t x, uint32_t y, uint32_t z) const { return x < sub[0] && y < sub[1] && z < sub[2]; }
  uint8_t at(uint32_t x, uint32_t y, uint32_t z) const { return v[(size_t(z) * sub[1] + y) * sub[0] + x]; }
  bool kept(uint32_t x, uint32_t y, uint32_t z) const {
    return opt.keep && (*opt.keep)[(size_t(z) * sub[1] + y) * sub[0] + x] != 0;
  }

  // Is the cube all present and of one value?
  bool uniform(uint32_t x0, uint32_t y0, uint32_t z0, uint32_t s, uint8_t& value) const {
    if (!present(x0 + s - 1, y0 + s - 1, z0 + s - 1))
      return false;
    value = at(x0, y0, z0);
    const bool k = kept(x0, y0, z0);
    for (uint32_t z = z0; z < z0 + s; ++z)
      for (uint32_t y = y0; y < y0 + s; ++y)
        for (uint32_t x = x0; x < x0 + s; ++x)
          if (at(x, y, z) != value || kept(x, y, z) != k)
            return false;
    return true;
  }

  void visit(uint32_t x0, uint32_t y0, uint32_t z0, uint32_t size, uint32_t depth, uint32_t code) {
    if (!present(x0, y0, z0))
      return; // all padding
    uint8_t value = 0;
    if (size == 1 || (size <= max_size && uniform(x0, y0, z0, size, value))) {
      if (size == 1)
        value = at(x0, y0, z0);
      OctreeNode n;
      n.code = code;
      for (uint32_t d = depth; d < levels; ++d)
        n.code = (n.code << 4) | 8u; // don't care below the node
      n.value = value;
      n.origin = {uint8_t(x0), uint8_t(y0), uint8_t(z0)};
      n.size = static_cast<uint8_t>(size);
      if (!(opt.remove_empty && value <= opt.threshold && !kept(x0, y0, z0)))
        out.push_back(n);
      return;
    }
    const uint32_t h = size / 2;
    for (uint32_t o = 0; o < 8; ++o)
      visit(x0 + (o & 1) * h, y0 + ((o >> 1) & 1) * h, z0 + ((o >> 2) & 1) * h, h, depth + 1, (code << 4) | o);
  }
};

} // namespace

std::vector<OctreeNode> build_octree(const std::vector<uint8_t>& values, const std::array<uint32_t, 3>& sub,
                                     const OctreeOptions& opt) {
  const uint32_t levels = octree_levels(sub);
  const uint32_t side = 1u << levels;
  const uint32_t max_size = opt.condensation == Condensation::none        ? 1
                            : opt.condensation == Condensation::one_level ? 2
                                                                          : side;
  Builder b{values, sub, levels, max_size, opt, {}};
  b.visit(0, 0, 0, side, 0, 0);
  return std::move(b.out);
}

} // namespace pwsim
