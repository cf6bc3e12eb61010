#include "octree_nodes.hpp"

#include <algorithm>
#include <cmath>

namespace pwsim {

std::vector<uint8_t> quantise_block(const Volume& vol, const Layout& L, uint32_t pe) {
  std::vector<uint8_t> out(L.voxels_per_pe());
  for (uint32_t s = 0; s < out.size(); ++s) {
    const auto q = L.point_of(pe, s);
    const double v = std::round(vol.at(q[0], q[1], q[2]));
    out[s] = static_cast<uint8_t>(std::clamp(v, 0.0, 255.0));
  }
  return out;
}

uint32_t region_bytes_raw(const OctreeNode& n) {
  const uint32_t e = n.size + 2u;
  return e * e * e; // one byte per voxel on the wire (the octree's 1-byte values)
}

std::vector<Voxel2> cut_region(const Classified& c, const HeldNode& h) {
  const int64_t e = h.node.size + 2;
  std::vector<Voxel2> r(static_cast<size_t>(e * e * e), Voxel2{0, 0});
  for (int64_t z = 0; z < e; ++z)
    for (int64_t y = 0; y < e; ++y)
      for (int64_t x = 0; x < e; ++x) {
        const int64_t gx = h.origin[0] - 1 + x, gy = h.origin[1] - 1 + y, gz = h.origin[2] - 1 + z;
        if (gx < 0 || gy < 0 || gz < 0 || gx >= c.dims[0] || gy >= c.dims[1] || gz >= c.dims[2])
          continue;
        const uint64_t gi = linear_index(c.dims, uint32_t(gx), uint32_t(gy), uint32_t(gz));
        r[static_cast<size_t>((z * e + y) * e + x)] = {c.opacity[gi], c.intensity[gi]};
      }
  return r;
}

SamplePoint node_sample_point(const Layout& L, const Mat3& R, const Vec3& ctr, const HeldNode& hn, bool nearest) {
  const double half = (hn.node.size - 1) / 2.0;
  const Vec3 cn{hn.origin[0] + half, hn.origin[1] + half, hn.origin[2] + half};
  // s_n = round(R (c_n - c) + c), then p_n = R^T (s_n - c) + c.
  Vec3 sn{};
  for (int i = 0; i < 3; ++i)
    sn[i] = std::round(R[i][0] * (cn[0] - ctr[0]) + R[i][1] * (cn[1] - ctr[1]) + R[i][2] * (cn[2] - ctr[2]) + ctr[i]);
  return sample_point(L, backward_map(R, ctr, sn), nearest);
}

Voxel2 sample_region(const HeldNode& hn, const SamplePoint& sp, bool nearest) {
  std::array<Voxel2, 8> cr{};
  if (sp.inside) {
    const int64_t e = hn.node.size + 2;
    for (int k = 0; k < (nearest ? 1 : 8); ++k) {
      const int64_t x = sp.base[0] + (k & 1) - (hn.origin[0] - 1);
      const int64_t y = sp.base[1] + ((k >> 1) & 1) - (hn.origin[1] - 1);
      const int64_t z = sp.base[2] + ((k >> 2) & 1) - (hn.origin[2] - 1);
      if (x >= 0 && y >= 0 && z >= 0 && x < e && y < e && z < e)
        cr[k] = hn.region[static_cast<size_t>((z * e + y) * e + x)];
    }
  }
  return interpolate(sp, cr, nearest);
}

std::array<uint32_t, 3> node_voxel(const HeldNode& hn, uint32_t v) {
  const uint32_t sz = hn.node.size;
  return {uint32_t(hn.origin[0]) + v % sz, uint32_t(hn.origin[1]) + (v / sz) % sz,
          uint32_t(hn.origin[2]) + v / (sz * sz)};
}

} // namespace pwsim
