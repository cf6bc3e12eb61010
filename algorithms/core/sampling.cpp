#include "sampling.hpp"

#include <algorithm>
#include <cmath>

namespace pwsim {

HaloBox halo_send_box(const LocalBlock& b, const Layout& L, int axis, int sign) {
  HaloBox box;
  for (int i = 0; i < 3; ++i) {
    const int64_t n = L.sub[i];
    box.lo[i] = i < axis ? b.origin[i] - b.h : b.origin[i];
    box.hi[i] = i < axis ? b.origin[i] + n + b.h : b.origin[i] + n;
  }
  if (sign > 0)
    box.lo[axis] = box.hi[axis] - b.h;
  else
    box.hi[axis] = box.lo[axis] + b.h;
  return box;
}

namespace {

// PE p's block geometry (no storage yet).
LocalBlock block_frame(const Layout& L, uint32_t p, int64_t h) {
  const auto b = L.block_of_pe(p);
  LocalBlock lb;
  lb.origin = {int64_t(b[0]) * L.sub[0], int64_t(b[1]) * L.sub[1], int64_t(b[2]) * L.sub[2]};
  lb.h = h;
  lb.ext = {L.sub[0] + 2 * h, L.sub[1] + 2 * h, L.sub[2] + 2 * h};
  return lb;
}

// The block's own voxels from `c`, row by row; padding beyond the volume
// and the halo are left as they are (0). `put(i, row, x)` writes voxel i
// of `c` at x of the row whose first voxel is at `row` (the block's index).
template <class Put> void fill_rows(const LocalBlock& lb, const Layout& L, const Classified& c, Put put) {
  const int64_t x0 = lb.origin[0], nx = std::min<int64_t>(L.sub[0], int64_t{c.dims[0]} - x0);
  for (int64_t z = lb.origin[2]; z < std::min<int64_t>(lb.origin[2] + L.sub[2], c.dims[2]); ++z)
    for (int64_t y = lb.origin[1]; y < std::min<int64_t>(lb.origin[1] + L.sub[1], c.dims[1]); ++y) {
      const uint64_t gi = linear_index(c.dims, uint32_t(x0), uint32_t(y), uint32_t(z));
      const size_t row = lb.index(x0, y, z);
      for (int64_t x = 0; x < nx; ++x)
        put(gi + uint64_t(x), row + size_t(x));
    }
}

void fill_own(LocalBlock& lb, const Layout& L, const Classified& c) {
  fill_rows(lb, L, c, [&](uint64_t i, size_t at) { lb.data[at] = {c.opacity[i], c.intensity[i]}; });
}

} // namespace

void LocalBlock::use_storage() {
  data = storage.data();
  stride = {ext[0], ext[0] * ext[1]};
}

LocalBlock own_block(const Layout& L, const Classified& c, uint32_t p, int64_t h) {
  LocalBlock lb = block_frame(L, p, h);
  lb.storage.assign(lb.voxels(), Voxel2{0, 0});
  lb.use_storage();
  fill_own(lb, L, c);
  return lb;
}

PeBlocks::PeBlocks(const Layout& L, const Classified& c, int64_t h) {
  const uint32_t P = L.blocks[0] * L.blocks[1] * L.blocks[2];
  // The store: every block's voxels (the padded volume) and h of 0 around.
  std::array<int64_t, 3> n{};
  for (int i = 0; i < 3; ++i)
    n[i] = int64_t{L.blocks[i]} * L.sub[i] + 2 * h;
  const size_t count = size_t(n[0] * n[1] * n[2]);
  const int zero = c.coded() ? c.code_of_zero() : -1;
  if (zero >= 0) {
    codes_ = ZeroedBuffer<uint8_t>(count);
    lut_.resize(256);
    for (int b = 0; b < 256; ++b) // stored byte b ^ zero is the code b
      lut_[size_t(b ^ zero)] = {c.code_opacity[size_t(b)], c.code_intensity[size_t(b)]};
  } else {
    store_ = ZeroedBuffer<Voxel2>(count);
  }
  blocks_.reserve(P);
  for (uint32_t p = 0; p < P; ++p) {
    LocalBlock lb = block_frame(L, p, h);
    lb.stride = {n[0], n[0] * n[1]};
    const size_t first = size_t((lb.origin[2] * n[1] + lb.origin[1]) * n[0] + lb.origin[0]);
    if (zero >= 0) {
      lb.codes = codes_.data() + first;
      lb.lut = lut_.data();
      uint8_t* out = codes_.data() + first;
      const auto z = static_cast<uint8_t>(zero);
      fill_rows(lb, L, c, [&](uint64_t i, size_t at) { out[at] = c.code[i] ^ z; });
    } else {
      lb.data = store_.data() + first;
      fill_own(lb, L, c);
    }
    blocks_.push_back(std::move(lb));
  }
}

void PeBlocks::hold_own(uint32_t p) {
  LocalBlock& lb = blocks_[p];
  if (!lb.storage.empty())
    return;
  lb.storage.resize(lb.voxels());
  Voxel2* out = lb.storage.data();
  for (int64_t z = 0; z < lb.ext[2]; ++z)
    for (int64_t y = 0; y < lb.ext[1]; ++y)
      for (int64_t x = 0; x < lb.ext[0]; ++x)
        *out++ = lb.at(lb.origin[0] - lb.h + x, lb.origin[1] - lb.h + y, lb.origin[2] - lb.h + z);
  lb.codes = nullptr;
  lb.lut = nullptr;
  lb.use_storage();
}

SamplePoint sample_point(const Layout& L, const std::array<double, 3>& p, Filter f) {
  SamplePoint sp;
  for (int i = 0; i < 3; ++i)
    if (p[i] < 0 || p[i] > L.vol[i] - 1.0)
      return sp;
  sp.inside = true;
  const bool nearest = f == Filter::nearest;
  for (int i = 0; i < 3; ++i) {
    const double b = nearest ? std::floor(p[i] + 0.5) : std::floor(p[i]);
    sp.base[i] = static_cast<int64_t>(b);
    sp.frac[i] = nearest ? 0.0 : p[i] - b;
  }
  return sp;
}

namespace {

// The uniform cubic B-spline's weights at fraction t for the taps at
// -1, 0, 1, 2: non-negative, summing to 1.
std::array<double, 4> bspline_weights(double t) {
  const double t2 = t * t, t3 = t2 * t, u = 1 - t;
  return {u * u * u / 6, (3 * t3 - 6 * t2 + 4) / 6, (-3 * t3 + 3 * t2 + 3 * t + 1) / 6, t3 / 6};
}

Voxel2 trilinear(const SamplePoint& sp, std::span<const Voxel2> corner) {
  double a = 0, i = 0;
  for (int k = 0; k < 8; ++k) {
    const double w = ((k & 1) ? sp.frac[0] : 1 - sp.frac[0]) * (((k >> 1) & 1) ? sp.frac[1] : 1 - sp.frac[1]) *
                     (((k >> 2) & 1) ? sp.frac[2] : 1 - sp.frac[2]);
    a += w * corner[k].a;
    i += w * corner[k].i;
  }
  return {static_cast<float>(a), static_cast<float>(i)};
}

Voxel2 tricubic(const SamplePoint& sp, std::span<const Voxel2> tap) {
  const auto wx = bspline_weights(sp.frac[0]), wy = bspline_weights(sp.frac[1]), wz = bspline_weights(sp.frac[2]);
  double a = 0, i = 0;
  for (int k = 0; k < 64; ++k) {
    const double w = wx[k & 3] * wy[(k >> 2) & 3] * wz[k >> 4];
    a += w * tap[k].a;
    i += w * tap[k].i;
  }
  return {static_cast<float>(a), static_cast<float>(i)};
}

} // namespace

Voxel2 interpolate(const SamplePoint& sp, std::span<const Voxel2> taps, Filter f) {
  if (!sp.inside)
    return {0, 0};
  switch (f) {
  case Filter::nearest:
    return taps[0];
  case Filter::trilinear:
    return trilinear(sp, taps);
  case Filter::tricubic:
    return tricubic(sp, taps);
  }
  return {0, 0};
}

std::array<uint32_t, 3> lattice_point(const Dims& d, uint32_t s) { return {s % d[0], (s / d[0]) % d[1], s / (d[0] * d[1])}; }

ScreenTarget target_of_point(const Layout& L, const std::array<uint32_t, 3>& q) {
  return {L.pe_of_point(q[0], q[1], q[2]), L.slot_of_point(q[0], q[1], q[2])};
}

ScreenTarget target_of_point(const Layout& L, uint32_t s) { return target_of_point(L, lattice_point(L.vol, s)); }

SamplePoint destination_sample_point(const Layout& L, const Mat3& R, const Vec3& ctr,
                                     const std::array<uint32_t, 3>& q, Filter f) {
  return sample_point(L, backward_map(R, ctr, {double(q[0]), double(q[1]), double(q[2])}), f);
}

SamplePoint destination_sample_point(const Layout& L, const Mat3& R, const Vec3& ctr, uint32_t s, Filter f) {
  return destination_sample_point(L, R, ctr, lattice_point(L.vol, s), f);
}

ScreenTarget screen_target(const Layout& L, const std::vector<uint32_t>& ss_of_voxel, uint32_t x, uint32_t y,
                           uint32_t z) {
  return target_of_point(L, ss_of_voxel[linear_index(L.vol, x, y, z)]);
}


} // namespace pwsim
