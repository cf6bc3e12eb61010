#include "octree_nodes.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "geometry.hpp"

namespace pwsim {

static_assert(sizeof(HeldNode) <= 28, "a frame holds one HeldNode a node: keep it small");

std::vector<uint8_t> quantise_block(const Volume& vol, const Layout& L, uint32_t pe) {
  std::vector<uint8_t> out(L.voxels_per_pe());
  const auto o = L.point_of(pe, 0); // the block's first voxel; slots run x fastest, row by row
  uint8_t* slot = out.data();
  for (uint32_t z = 0; z < L.sub[2]; ++z)
    for (uint32_t y = 0; y < L.sub[1]; ++y) {
      const float* row = &vol.v[linear_index(vol.dims, o[0], o[1] + y, o[2] + z)];
      for (uint32_t x = 0; x < L.sub[0]; ++x) // clamped, then rounded half away: std::round, then clamped
        *slot++ = static_cast<uint8_t>(round_half_away(std::clamp(double{row[x]}, 0.0, 255.0)));
    }
  return out;
}

uint32_t region_bytes_raw(const OctreeNode& n, Filter f) {
  const auto e = static_cast<uint32_t>(n.size + 2 * region_margin(f));
  return e * e * e; // one byte per voxel on the wire (the octree's 1-byte values)
}

void carry_region(HeldNode& h, Filter f) {
  h.carries_region = true;
  h.margin = region_margin(f);
}

std::vector<HeldNode> held_nodes(const std::vector<OctreeNode>& nodes, const Layout& L, uint32_t pe) {
  const auto b = L.block_of_pe(pe);
  const std::array<int64_t, 3> base{int64_t(b[0]) * L.sub[0], int64_t(b[1]) * L.sub[1], int64_t(b[2]) * L.sub[2]};
  const auto at = [&](int i, uint8_t o) { return static_cast<int32_t>(base[size_t(i)] + o); };
  std::vector<HeldNode> out;
  out.reserve(nodes.size());
  for (const auto& n : nodes)
    out.push_back({n, {at(0, n.origin[0]), at(1, n.origin[1]), at(2, n.origin[2])}, {}});
  return out;
}

SamplePoint node_sample_point(const Layout& L, const Mat3& R, const Vec3& ctr, const HeldNode& hn, Filter f) {
  const double half = (hn.node.size - 1) / 2.0;
  const Vec3 cn{hn.origin[0] + half, hn.origin[1] + half, hn.origin[2] + half};
  // s_n = round(R (c_n - c) + c), then p_n = R^T (s_n - c) + c.
  Vec3 sn{};
  for (int i = 0; i < 3; ++i)
    sn[i] = std::round(R[i][0] * (cn[0] - ctr[0]) + R[i][1] * (cn[1] - ctr[1]) + R[i][2] * (cn[2] - ctr[2]) + ctr[i]);
  return sample_point(L, backward_map(R, ctr, sn), f);
}

SamplePoint node_sample_point(const Layout& L, const Mat3& R, const Vec3& ctr, const std::vector<uint32_t>& ss_of_voxel,
                              const HeldNode& hn, Filter f) {
  if (hn.node.voxels() != 1)
    return node_sample_point(L, R, ctr, hn, f);
  const auto& q = hn.origin;
  const uint32_t s = ss_of_voxel[linear_index(L.vol, uint32_t(q[0]), uint32_t(q[1]), uint32_t(q[2]))];
  return destination_sample_point(L, R, ctr, s, f);
}

SamplePoint node_voxel_sample_point(const Layout& L, const Mat3& R, const Vec3& ctr,
                                    const std::vector<uint32_t>& ss_of_voxel, const HeldNode& hn, uint32_t v,
                                    Filter f) {
  const auto q = node_voxel(hn, v);
  return destination_sample_point(L, R, ctr, ss_of_voxel[linear_index(L.vol, q[0], q[1], q[2])], f);
}

namespace {

// Calls f(x, y, z) for each voxel the sample at sp reads; stops at the
// first for which f returns false, and returns false then.
template <class F> bool each_tap(const SamplePoint& sp, Filter filter, F f) {
  for (int k = 0; k < tap_count(filter); ++k) {
    const auto q = tap_voxel(sp, filter, k);
    if (!f(q[0], q[1], q[2]))
      return false;
  }
  return true;
}

bool beyond_volume(const Dims& vol, int64_t x, int64_t y, int64_t z) { return !in_volume(vol, {x, y, z}); }

} // namespace

bool reads_only_node(const SamplePoint& sp, const HeldNode& hn, Filter f) {
  if (!sp.inside)
    return false;
  const int64_t s = hn.node.size;
  return each_tap(sp, f, [&](int64_t x, int64_t y, int64_t z) {
    return x >= hn.origin[0] && x < hn.origin[0] + s && y >= hn.origin[1] && y < hn.origin[1] + s &&
           z >= hn.origin[2] && z < hn.origin[2] + s;
  });
}

bool region_holds(const HeldNode& hn, const SamplePoint& sp, Filter f, const Dims& vol) {
  if (!sp.inside)
    return true;
  const int64_t m = hn.margin, e = hn.node.size + 2 * m;
  const int64_t lo[3] = {hn.origin[0] - m, hn.origin[1] - m, hn.origin[2] - m};
  return each_tap(sp, f, [&](int64_t x, int64_t y, int64_t z) {
    if (beyond_volume(vol, x, y, z))
      return true; // outside the volume: reads 0, needs nothing
    return x >= lo[0] && x < lo[0] + e && y >= lo[1] && y < lo[1] + e && z >= lo[2] && z < lo[2] + e;
  });
}

namespace {

// The classified pair of in-volume voxel q: from the classified volume, or
// from the block of the PE that owns q.
// Voxel gi's pair: from the pairs, or from the codes where only they were
// made (ClassifyFor::codes_when_they_do), bit for bit the same.
Voxel2 pair_of(const Classified& c, uint64_t gi) {
  if (!c.opacity.empty())
    return {c.opacity[gi], c.intensity[gi]};
  const uint8_t b = c.code[gi];
  return {c.code_opacity[b], c.code_intensity[b]};
}

struct FromClassified {
  const Classified& c;
  Voxel2 operator()(const std::array<int64_t, 3>& q) const {
    return pair_of(c, linear_index(c.dims, uint32_t(q[0]), uint32_t(q[1]), uint32_t(q[2])));
  }
};
struct FromBlocks {
  const PeBlocks& blk;
  const Layout& L;
  Voxel2 operator()(const std::array<int64_t, 3>& q) const {
    return blk[L.pe_of_point(uint32_t(q[0]), uint32_t(q[1]), uint32_t(q[2]))].at(q[0], q[1], q[2]);
  }
  // Every tap of `sp`, read as operator() reads them, when the taps' box
  // lies in the volume, in the carried voxels [lo, lo + e) on every axis and
  // in one PE's own voxels (so that PE owns every tap): true. Else false,
  // nothing read. One owner found for all the taps instead of one a tap.
  bool read_all(const SamplePoint& sp, Filter f, const std::array<int64_t, 3>& lo, int64_t e, Voxel2* taps) const {
    const int span = taps_per_axis(f) - 1;
    const auto a = tap_voxel(sp, f, 0);
    std::array<uint32_t, 3> owner{};
    for (int ax = 0; ax < 3; ++ax) {
      const int64_t b = a[ax] + span;
      if (a[ax] < lo[ax] || b >= lo[ax] + e || a[ax] < 0 || b >= int64_t{L.vol[ax]})
        return false;
      owner[ax] = uint32_t(a[ax]) / L.sub[ax];
      if (uint32_t(b) / L.sub[ax] != owner[ax])
        return false;
    }
    const LocalBlock& ob = blk[L.pe_of_block(owner[0], owner[1], owner[2])];
    const size_t first = ob.index(a[0], a[1], a[2]);
    const int fo = first_tap(f);
    for (int k = 0; k < tap_count(f); ++k) {
      const auto o = tap_offset(f, k);
      const size_t i = first + size_t((o[2] - fo) * ob.stride[1] + (o[1] - fo) * ob.stride[0] + (o[0] - fo));
      taps[k] = ob.codes ? ob.lut[ob.codes[i]] : ob.data[i];
    }
    return true;
  }
};

// sample_region with the pairs read by `read`.
template <class Read> Voxel2 sample_region_by(Read read, const Dims& vol, const HeldNode& hn, const SamplePoint& sp,
                                              Filter f) {
  std::array<Voxel2, max_taps> taps{};
  if (sp.inside) {
    const int64_t m = hn.margin, e = hn.node.size + 2 * m;
    if constexpr (std::is_same_v<Read, FromBlocks>) {
      if (read.read_all(sp, f, {hn.origin[0] - m, hn.origin[1] - m, hn.origin[2] - m}, e, taps.data()))
        return interpolate(sp, taps, f);
    }
    for (int k = 0; k < tap_count(f); ++k) {
      const auto q = tap_voxel(sp, f, k);
      const int64_t x = q[0] - (hn.origin[0] - m), y = q[1] - (hn.origin[1] - m), z = q[2] - (hn.origin[2] - m);
      if (x < 0 || y < 0 || z < 0 || x >= e || y >= e || z >= e || !in_volume(vol, q))
        continue; // outside the carried voxels, or outside the volume (0 in the region)
      taps[k] = read(q);
    }
  }
  return interpolate(sp, taps, f);
}

} // namespace

Voxel2 node_value(const Classified& c, const HeldNode& hn) { return FromClassified{c}(hn.origin64()); }

Voxel2 node_value(const PeBlocks& blk, const Layout& L, const HeldNode& hn) {
  return FromBlocks{blk, L}(hn.origin64());
}

std::vector<uint8_t> exact_keep_flags(const Layout& L, const Classified& c, const Mat3& R, const Vec3& ctr,
                                      const std::vector<uint32_t>& ss_of_voxel, uint32_t pe, Filter f) {
  std::vector<uint8_t> keep(L.voxels_per_pe(), 0);
  for (uint32_t slot = 0; slot < keep.size(); ++slot) {
    const auto q = L.point_of(pe, slot);
    if (!L.present(q))
      continue;
    const uint32_t s = ss_of_voxel[linear_index(L.vol, q[0], q[1], q[2])];
    const SamplePoint sp = destination_sample_point(L, R, ctr, s, f);
    if (!sp.inside)
      continue;
    const bool all_clear = each_tap(sp, f, [&](int64_t x, int64_t y, int64_t z) {
      if (beyond_volume(L.vol, x, y, z))
        return true;
      return pair_of(c, linear_index(c.dims, uint32_t(x), uint32_t(y), uint32_t(z))).a == 0.0f;
    });
    keep[slot] = all_clear ? 0 : 1;
  }
  return keep;
}

void order_by_size(std::vector<HeldNode>& nodes) {
  std::stable_sort(nodes.begin(), nodes.end(),
                   [](const HeldNode& a, const HeldNode& b) { return a.node.voxels() > b.node.voxels(); });
}

Voxel2 sample_region(const Classified& c, const HeldNode& hn, const SamplePoint& sp, Filter f) {
  return sample_region_by(FromClassified{c}, c.dims, hn, sp, f);
}

Voxel2 sample_region(const PeBlocks& blk, const Layout& L, const HeldNode& hn, const SamplePoint& sp, Filter f) {
  return sample_region_by(FromBlocks{blk, L}, L.vol, hn, sp, f);
}

void prefetch_node_point(const Layout& L, const std::vector<uint32_t>& ss_of_voxel, const HeldNode& hn) {
  if (hn.node.voxels() == 1)
    __builtin_prefetch(
        &ss_of_voxel[linear_index(L.vol, uint32_t(hn.origin[0]), uint32_t(hn.origin[1]), uint32_t(hn.origin[2]))]);
}

void prefetch_region(const PeBlocks& blk, const Layout& L, const SamplePoint& sp, Filter f) {
  if (!sp.inside)
    return;
  const auto a = tap_voxel(sp, f, 0);
  if (!in_volume(L.vol, a))
    return;
  const LocalBlock& ob = blk[L.pe_of_point(uint32_t(a[0]), uint32_t(a[1]), uint32_t(a[2]))];
  const size_t first = ob.index(a[0], a[1], a[2]);
  const int n = taps_per_axis(f);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y) {
      const size_t i = first + size_t(z * ob.stride[1] + y * ob.stride[0]);
      if (ob.codes)
        __builtin_prefetch(ob.codes + i);
      else
        __builtin_prefetch(ob.data + i);
    }
}

std::array<uint32_t, 3> node_voxel(const HeldNode& hn, uint32_t v) {
  const uint32_t sz = hn.node.size;
  return {uint32_t(hn.origin[0]) + v % sz, uint32_t(hn.origin[1]) + (v / sz) % sz,
          uint32_t(hn.origin[2]) + v / (sz * sz)};
}

OctreeOptions octree_options(const OctreeVariant& v, double threshold) {
  OctreeOptions oo;
  oo.condensation = v.condensation;
  oo.remove_empty = v.remove_empty;
  oo.threshold = threshold;
  return oo;
}

std::vector<OctreeNode> pe_octree(const Volume& vol, const Layout& L, uint32_t pe, const OctreeVariant& v,
                                  double threshold) {
  return build_octree(quantise_block(vol, L, pe), L.sub, octree_options(v, threshold));
}

const OctreeStore::Built* OctreeStore::match(const Volume& vol, const Layout& L, const OctreeVariant& v,
                                             double threshold) const {
  for (const Built& b : built_)
    if (b.vol == &vol && b.dims == L.vol && b.blocks == L.blocks && b.sub == L.sub && b.rows == L.grid.rows &&
        b.cols == L.grid.cols && b.tiles_x == L.tiles_x && b.tiles_y == L.tiles_y &&
        b.condensation == v.condensation && b.remove_empty == v.remove_empty && b.threshold == threshold)
      return &b;
  return nullptr;
}

void OctreeStore::add(const Volume& vol, const Layout& L, const OctreeVariant& v, double threshold) {
  if (match(vol, L, v, threshold))
    return;
  Built b{&vol,    L.vol,         L.blocks,       L.sub,     L.grid.rows, L.grid.cols, L.tiles_x,
          L.tiles_y, v.condensation, v.remove_empty, threshold, {}};
  b.nodes.resize(L.grid.pe_count());
  for (uint32_t p = 0; p < L.grid.pe_count(); ++p)
    b.nodes[p] = pe_octree(vol, L, p, v, threshold);
  built_.push_back(std::move(b));
}

const std::vector<std::vector<OctreeNode>>* OctreeStore::find(const Volume& vol, const Layout& L,
                                                              const OctreeVariant& v, double threshold) const {
  const Built* b = match(vol, L, v, threshold);
  return b ? &b->nodes : nullptr;
}

} // namespace pwsim
