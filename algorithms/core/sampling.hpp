// The pure sampling kernels: the classified voxel pair, the screen-space
// sample record, a PE's halo'd block of classified data, the trilinear (or
// nearest) sample and where a voxel's sample goes. No machine model here:
// the machine-bound parts (the halo exchange, the corner fetches) are in
// simd/machine_kernels.hpp.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "classify.hpp"
#include "filter.hpp"
#include "layout.hpp"
#include "zeroed_buffer.hpp"

namespace pwsim {

struct Voxel2 {
  float a, i; // classified opacity and intensity
};

// What a sample send carries: float32 intensity and opacity, and the
// screen-space slot in the destination PE's block (16 bits on the wire).
struct SampleRecord {
  float intensity;
  float opacity;
  uint32_t slot;
};
inline constexpr uint32_t sample_wire_bytes = 10;

// A PE's classified block with its halo: the (n + 2h)^3 voxels it holds,
// x fastest, with strides `stride` (voxels from one row, and one plane,
// to the next). The voxels live in the block's own storage (own_block, or
// a PeBlocks copy of its own), read and written through `data`, or in the
// PeBlocks's shared store (strides of the padded volume): pairs through
// `data`, or bytes through `codes`, each the pair lut[code] (a coded
// store, read only). Move-only (it may point into its own storage).
struct LocalBlock {
  std::array<int64_t, 3> origin; // global coordinates of the block's first voxel
  std::array<int64_t, 3> ext;    // n + 2h
  int64_t h;
  Voxel2* data = nullptr;         // the voxel at origin - h (nullptr when coded)
  const uint8_t* codes = nullptr; // a coded store: the code of the voxel at origin - h
  const Voxel2* lut = nullptr;    // and the pair of each code
  std::array<int64_t, 2> stride{}; // y, z
  std::vector<Voxel2> storage;    // the block's own; empty when it reads a shared store
  LocalBlock() = default;
  LocalBlock(LocalBlock&&) = default;
  LocalBlock& operator=(LocalBlock&&) = default;
  LocalBlock(const LocalBlock&) = delete;
  LocalBlock& operator=(const LocalBlock&) = delete;
  bool contains(int64_t x, int64_t y, int64_t z) const {
    return x >= origin[0] - h && x < origin[0] - h + ext[0] && y >= origin[1] - h && y < origin[1] - h + ext[1] &&
           z >= origin[2] - h && z < origin[2] - h + ext[2];
  }
  // The voxel's pair, from either store.
  Voxel2 at(int64_t x, int64_t y, int64_t z) const {
    const size_t i = index(x, y, z);
    return codes ? lut[codes[i]] : data[i];
  }
  // A writable voxel: a block of pairs only (not coded).
  Voxel2& ref(int64_t x, int64_t y, int64_t z) { return data[index(x, y, z)]; }
  size_t index(int64_t x, int64_t y, int64_t z) const {
    const int64_t lx = x - origin[0] + h, ly = y - origin[1] + h, lz = z - origin[2] + h;
    return static_cast<size_t>(lz * stride[1] + ly * stride[0] + lx);
  }
  size_t voxels() const { return static_cast<size_t>(ext[0] * ext[1] * ext[2]); }
  // Points `data` at `storage`, filled (ext strides).
  void use_storage();
};

template <class T> std::span<std::byte> bytes_of(std::vector<T>& v) {
  return {reinterpret_cast<std::byte*>(v.data()), v.size() * sizeof(T)};
}

// PE p's block of `c` with room for an h-voxel halo (filled with 0).
LocalBlock own_block(const Layout& L, const Classified& c, uint32_t p, int64_t h);

// Every PE's own block of `c` with room for an h-voxel halo. Host storage:
// a PE's halo holds copies of its neighbours' voxels (or 0 beyond the
// volume), so every PE's block is a window of one store, the classified
// volume padded by h voxels of 0 on every side: the host keeps the volume
// once instead of P halo'd copies (4 to 27 times the voxels on thin
// sub-volumes). When `c` is coded (Classified::code) and a code stands for
// the pair (0, 0), the store holds the codes, 1 byte a voxel instead of 8,
// and a table of their pairs; every read gives the same pair. A PE whose
// halo receives other values than its window holds (a record changed in
// transit) gets a copy of its own first (hold_own), of pairs. Move-only.
class PeBlocks {
public:
  PeBlocks() = default;
  PeBlocks(const Layout& L, const Classified& c, int64_t h);
  LocalBlock& operator[](uint32_t p) { return blocks_[p]; }
  const LocalBlock& operator[](uint32_t p) const { return blocks_[p]; }
  size_t size() const { return blocks_.size(); }
  bool coded() const { return !lut_.empty(); }
  // PE p's block from now on in storage of its own (a copy of its window).
  void hold_own(uint32_t p);

private:
  ZeroedBuffer<Voxel2> store_;
  ZeroedBuffer<uint8_t> codes_; // a coded store: code ^ zero_code, so that its zeros are the pair (0, 0)
  std::vector<Voxel2> lut_;     // and the pair of each stored byte
  std::vector<LocalBlock> blocks_;
};
// The h-thick slab a PE sends in one halo phase: next to face `sign` along
// `axis`, over the coordinates already filled (earlier axes include their
// halo). Global coordinates, [lo, hi).
struct HaloBox {
  std::array<int64_t, 3> lo, hi;
  uint64_t count() const { return uint64_t(hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]); }
};
HaloBox halo_send_box(const LocalBlock& b, const Layout& L, int axis, int sign);

// A sample point: whether p lies in [0, N-1]^3 (outside, the sample is 0:
// docs/conventions.md), the lattice voxel at or below it (nearest: the
// voxel nearest it, round half up) and the fractions. The sample reads
// tap_count(f) voxels, tap k at base + tap_offset(f, k) (filter.hpp);
// interpolate() takes them in that order, as the caller read them from its
// block or fetched them. Taps outside the volume read 0 (the trilinear
// filter gives them weight 0; the tricubic one reads the zero padding).
struct SamplePoint {
  bool inside = false;
  std::array<int64_t, 3> base{};
  std::array<double, 3> frac{};
};
SamplePoint sample_point(const Layout& L, const std::array<double, 3>& p, Filter f);
Voxel2 interpolate(const SamplePoint& sp, std::span<const Voxel2> taps, Filter f);
// The global coordinates of tap k of a sample.
inline std::array<int64_t, 3> tap_voxel(const SamplePoint& sp, Filter f, int k) {
  const auto o = tap_offset(f, k);
  return {sp.base[0] + o[0], sp.base[1] + o[1], sp.base[2] + o[2]};
}
inline bool in_volume(const Dims& d, const std::array<int64_t, 3>& q) {
  return q[0] >= 0 && q[1] >= 0 && q[2] >= 0 && q[0] < d[0] && q[1] < d[1] && q[2] < d[2];
}
// The taps of many samples, tap_count(f) per sample, sample after sample.
struct TapBlock {
  Filter filter = Filter::trilinear;
  std::vector<Voxel2> v;
  TapBlock(Filter f, size_t samples) : filter(f), v(samples * tap_count(f), Voxel2{0, 0}) {}
  // Every tap 0 again for `samples` samples, keeping the buffer.
  void reset(Filter f, size_t samples) {
    filter = f;
    v.assign(samples * tap_count(f), Voxel2{0, 0});
  }
  std::span<const Voxel2> of(size_t k) const { return {v.data() + k * tap_count(filter), size_t(tap_count(filter))}; }
  Voxel2& at(size_t k, int tap) { return v[k * tap_count(filter) + tap]; }
};
// The sample point of screen-space lattice point `s` (its lattice index,
// x fastest): its reconstruction point p = R^T (s - c) + c. Variant 0
// samples every voxel q at the point of its destination s = P(q).
// The coordinates of screen-space lattice index s (x fastest).
std::array<uint32_t, 3> lattice_point(const Dims& d, uint32_t s);
SamplePoint destination_sample_point(const Layout& L, const Mat3& R, const Vec3& ctr, uint32_t s, Filter f);
// The same from the point's coordinates (lattice_point(L.vol, s)), for a
// caller that needs them for its target too.
SamplePoint destination_sample_point(const Layout& L, const Mat3& R, const Vec3& ctr,
                                     const std::array<uint32_t, 3>& q, Filter f);

// Where the sample of voxel (x, y, z) goes: the PE owning its screen-space
// point under the assignment, and the point's slot in that PE's block.
struct ScreenTarget {
  uint32_t pe, slot;
};
// Where the sample for screen-space lattice index s goes: its PE and slot.
ScreenTarget target_of_point(const Layout& L, uint32_t s);
ScreenTarget target_of_point(const Layout& L, const std::array<uint32_t, 3>& q); // q = lattice_point(L.vol, s)
ScreenTarget screen_target(const Layout& L, const std::vector<uint32_t>& ss_of_voxel, uint32_t x, uint32_t y,
                           uint32_t z);

} // namespace pwsim
