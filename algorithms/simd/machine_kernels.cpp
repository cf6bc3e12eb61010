#include "machine_kernels.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

#include "kernel_costs.hpp"

namespace pwsim {

void check_memory(const Machine& m, const MemoryUse& u, const std::string& what) {
  check_memory(static_cast<uint64_t>(m.spec().params().pe_memory_bytes), m.spec().source_of("pe_memory_bytes"), u,
               what);
}

PeBlocks classify_and_exchange(Machine& m, const Layout& L, const Classified& c, const KernelCosts& k,
                                              const FrameOptions& opt, int64_t h) {
  const uint64_t V = L.voxels_per_pe();
  m.compute_all(k.classify * V, {}, "classify");
  if (opt.table_shading)
    m.compute_all(k.quantise_normal * V, {}, "quantise_normal");
  else if (opt.shading)
    m.compute_all(k.shade * V * std::max<uint32_t>(1, opt.lights), {}, "shade");
  return exchange_halo(m, L, c, h, opt.table_shading ? 2 : 0);
}

void build_shading_table(Machine& m, const KernelCosts& k, const FrameOptions& opt) {
  if (opt.table_shading)
    m.compute_all(k.shade_table_entry * opt.shading_table_entries * std::max<uint32_t>(1, opt.lights), {},
                  "shading_table");
}

namespace {

// The voxels of `box` (global coordinates, within b's halo'd extent), x
// fastest, row by row, out of the block into `records`.
void pack_box(const LocalBlock& b, const HaloBox& box, Voxel2* records) {
  for (int64_t z = box.lo[2]; z < box.hi[2]; ++z)
    for (int64_t y = box.lo[1]; y < box.hi[1]; ++y)
      for (int64_t x = box.lo[0]; x < box.hi[0]; ++x)
        *records++ = b.at(x, y, z);
}

// The records of `box` into PE p's block. Where its block reads the shared
// store (PeBlocks) and already holds exactly these bytes, as it does unless
// a record changed in transit, nothing is written; otherwise the PE first
// takes a copy of its own, so no other PE's voxels change.
void deliver_box(PeBlocks& blk, uint32_t p, const HaloBox& box, const Voxel2* records) {
  for (int64_t z = box.lo[2]; z < box.hi[2]; ++z)
    for (int64_t y = box.lo[1]; y < box.hi[1]; ++y)
      for (int64_t x = box.lo[0]; x < box.hi[0]; ++x, ++records) {
        const Voxel2 held = blk[p].at(x, y, z);
        if (std::memcmp(&held, records, sizeof(Voxel2)) == 0)
          continue;
        blk.hold_own(p);
        blk[p].ref(x, y, z) = *records;
      }
}

} // namespace

PeBlocks exchange_halo(Machine& m, const Layout& L, const Classified& c, int64_t h, uint32_t extra_wire_bytes_per_voxel) {
  const uint32_t P = m.topology().pe_count();
  PeBlocks blk(L, c, h);
  // Every PE's window of the shared store already holds what its halo
  // would receive, so the records are packed and delivered only when a
  // transit hook watches them (and may change them: deliver_box). One
  // buffer for every phase's records, sized for the largest slab (which
  // phase that is depends on the sub-volume's shape).
  const bool carry = m.observes_transit();
  uint64_t most = 0;
  for (int axis = 0; axis < 3; ++axis)
    most = std::max(most, halo_send_box(blk[0], L, axis, +1).count());
  ZeroedBuffer<Voxel2> buffer(carry ? size_t(P) * most : 0);
  for (int axis = 0; axis < 3; ++axis)
    for (int sign : {+1, -1}) {
      std::vector<uint8_t> active(P, 0);
      std::vector<RouterRequest> req;
      for (uint32_t p = 0; p < P; ++p) {
        auto b = L.block_of_pe(p);
        const int64_t nb = int64_t(b[axis]) + sign;
        if (nb < 0 || nb >= L.blocks[axis])
          continue; // the volume's face: the halo stays 0
        b[axis] = static_cast<uint32_t>(nb);
        active[p] = 1;
        req.push_back({p, L.pe_of_block(b[0], b[1], b[2])});
      }
      if (req.empty())
        continue;
      const uint64_t count = halo_send_box(blk[0], L, axis, sign).count();
      if (carry && req.size() * count > buffer.size())
        throw std::logic_error("exchange_halo: a slab larger than the records buffer");
      const std::span<Voxel2> records(buffer.data(), carry ? req.size() * count : 0);
      for (size_t k = 0; carry && k < req.size(); ++k) {
        auto& lb = blk[req[k].src_pe];
        pack_box(lb, halo_send_box(lb, L, axis, sign), records.data() + k * count);
      }
      const auto bytes = static_cast<uint32_t>(count * sizeof(Voxel2));
      const auto wire = static_cast<uint32_t>(count * (sizeof(Voxel2) + extra_wire_bytes_per_voxel));
      const std::string label = std::string("halo_") + "xyz"[axis] + (sign > 0 ? "+" : "-");
      if (axis < 2) {
        const Dir d = axis == 0 ? (sign > 0 ? Dir::E : Dir::W) : (sign > 0 ? Dir::S : Dir::N);
        // On the grid the x/y neighbour block is the X-net neighbour.
        m.xnet_shift_data(d, 1, active, std::as_writable_bytes(records), bytes, wire, label);
      } else {
        m.router_send_data(req, std::as_writable_bytes(records), bytes, wire, label);
      }
      for (size_t k = 0; carry && k < req.size(); ++k)
        deliver_box(blk, req[k].dst_pe, halo_send_box(blk[req[k].src_pe], L, axis, sign), records.data() + k * count);
    }
  return blk;
}

TapOffsets::TapOffsets(const PeBlocks& blk, Filter f) : filter(f) {
  if (blk.size() == 0)
    return;
  stride = blk[0].stride;
  const int fo = first_tap(f);
  for (int c = 0; c < tap_count(f); ++c) {
    const auto o = tap_offset(f, c);
    offset[c] = size_t((o[2] - fo) * stride[1] + (o[1] - fo) * stride[0] + (o[0] - fo));
  }
}

bool TapOffsets::read_local(const Layout& L, const LocalBlock& b, const SamplePoint& sp, Voxel2* out) const {
  const int span = taps_per_axis(filter) - 1;
  const auto lo = tap_voxel(sp, filter, 0);
  const std::array<int64_t, 3> hi{lo[0] + span, lo[1] + span, lo[2] + span};
  if (!(in_volume(L.vol, lo) && in_volume(L.vol, hi) && b.contains(lo[0], lo[1], lo[2]) &&
        b.contains(hi[0], hi[1], hi[2])))
    return false;
  if (b.stride != stride) { // a block holding a copy of its own
    for (int c = 0; c < tap_count(filter); ++c) {
      const auto q = tap_voxel(sp, filter, c);
      out[c] = b.at(q[0], q[1], q[2]);
    }
    return true;
  }
  const size_t first = b.index(lo[0], lo[1], lo[2]);
  if (b.codes) {
    const uint8_t* codes = b.codes + first;
    for (int c = 0; c < tap_count(filter); ++c)
      out[c] = b.lut[codes[offset[c]]];
    return true;
  }
  const Voxel2* pairs = b.data + first;
  for (int c = 0; c < tap_count(filter); ++c)
    out[c] = pairs[offset[c]];
  return true;
}

const TapBlock& gather_corners(Machine& m, const Layout& L, PeBlocks& blk, std::span<const SamplePoint> sp,
                               std::span<const uint32_t> pes, Filter f, uint64_t* fetched, TapGather& g) {
  const size_t n = sp.size();
  const int count = tap_count(f);
  g.taps.reset(f, n);
  for (int c = 0; c < count; ++c) {
    g.req[c].clear();
    g.who[c].clear();
    g.where[c].clear();
  }
  const TapOffsets offsets(blk, f);
  for (uint32_t k = 0; k < n; ++k) {
    if (!sp[k].inside)
      continue;
    const uint32_t p = pes.empty() ? k : pes[k];
    if (offsets.read_local(L, blk[p], sp[k], &g.taps.at(k, 0)))
      continue;
    for (int c = 0; c < count; ++c) {
      const auto q = tap_voxel(sp[k], f, c);
      if (!in_volume(L.vol, q))
        continue; // outside the volume: reads 0
      if (blk[p].contains(q[0], q[1], q[2])) {
        g.taps.at(k, c) = blk[p].at(q[0], q[1], q[2]);
      } else {
        g.req[c].push_back({p, L.pe_of_point(uint32_t(q[0]), uint32_t(q[1]), uint32_t(q[2]))});
        g.who[c].push_back(k);
        g.where[c].push_back(q);
      }
    }
  }
  for (int c = 0; c < count; ++c) {
    if (g.req[c].empty())
      continue;
    g.rec.resize(g.req[c].size());
    for (size_t i = 0; i < g.rec.size(); ++i)
      g.rec[i] = blk[g.req[c][i].dst_pe].at(g.where[c][i][0], g.where[c][i][1], g.where[c][i][2]); // the owner's voxel
    m.router_fetch_data(g.req[c], bytes_of(g.rec), sizeof(Voxel2), sizeof(Voxel2), "neighbour_fetch");
    for (size_t i = 0; i < g.rec.size(); ++i)
      g.taps.at(g.who[c][i], c) = g.rec[i];
    if (fetched)
      *fetched += g.rec.size();
  }
  return g.taps;
}

namespace {

// composite_frame from PE p's columns, columns_of(p, &done).
template <class Columns> Image composite_pes(Machine& m, const Layout& L, double termination, Columns columns_of) {
  const uint32_t P = m.topology().pe_count();
  std::vector<std::vector<ColumnCA>> col(P);
  std::vector<uint64_t> work(P, uint64_t{L.voxels_per_pe()});
  for (uint32_t p = 0; p < P; ++p) {
    uint64_t done = 0;
    col[p] = columns_of(p, &done);
    if (termination < 1.0)
      work[p] = done;
  }
  const uint64_t cyc = KernelCosts::from(m.spec()).composite;
  for (auto& w : work)
    w *= cyc;
  m.compute(work, "composite_local");
  return composite_tree(m, L, col, termination);
}

} // namespace

Image composite_frame(Machine& m, const Layout& L, const std::vector<std::vector<SampleRecord>>& ss,
                      double termination) {
  return composite_pes(m, L, termination,
                       [&](uint32_t p, uint64_t* done) { return composite_columns(L, ss[p], termination, done); });
}

Image composite_frame(Machine& m, const Layout& L, std::span<const Voxel2> ss, double termination,
                      std::span<const uint8_t> written) {
  const size_t V = L.voxels_per_pe();
  const std::vector<Voxel2> zeros(written.empty() ? 0 : V, Voxel2{0, 0}); // a PE that received nothing
  return composite_pes(m, L, termination, [&](uint32_t p, uint64_t* done) {
    const bool none = !written.empty() && !written[p];
    return composite_columns(L, none ? std::span<const Voxel2>(zeros) : ss.subspan(p * V, V), termination, done);
  });
}

Image composite_tree(Machine& m, const Layout& L, std::vector<std::vector<ColumnCA>>& col, double termination) {
  const uint64_t cyc = KernelCosts::from(m.spec()).composite;
  const uint32_t P = m.topology().pe_count();
  const uint32_t cols = L.sub[0] * L.sub[1];
  for (uint32_t span = 1; span < L.blocks[2]; span *= 2) {
    std::vector<RouterRequest> req;
    std::vector<ColumnCA> rec;
    std::vector<uint8_t> receivers(P, 0);
    for (uint32_t p = 0; p < P; ++p) {
      const auto b = L.block_of_pe(p);
      if (b[2] % (2 * span) != span)
        continue;
      const uint32_t front = L.pe_of_block(b[0], b[1], b[2] - span);
      req.push_back({p, front});
      receivers[front] = 1;
      rec.insert(rec.end(), col[p].begin(), col[p].end());
    }
    const auto bytes = static_cast<uint32_t>(cols * sizeof(ColumnCA));
    m.router_send_data(req, bytes_of(rec), bytes, bytes, "composite_tree");
    m.compute_all(cyc * cols, receivers, "composite_tree");
    for (size_t k = 0; k < req.size(); ++k)
      combine_columns(col[req[k].dst_pe], std::span<const ColumnCA>(rec).subspan(k * cols, cols), termination);
  }
  return image_from_roots(L, col);
}

namespace {

// SIMD sends: step k carries every PE's k-th segment. Returns per
// receiver: (column | z0 << 16, CA).
std::vector<std::vector<std::pair<uint32_t, ColumnCA>>> send_segments(Machine& m,
                                                                      const std::vector<std::vector<Segment>>& seg) {
  const auto P = static_cast<uint32_t>(seg.size());
  size_t steps = 0;
  for (const auto& l : seg)
    steps = std::max(steps, l.size());
  std::vector<std::vector<std::pair<uint32_t, ColumnCA>>> got(P);
  for (size_t k = 0; k < steps; ++k) {
    std::vector<RouterRequest> req;
    std::vector<SegmentRecord> rec;
    for (uint32_t p = 0; p < P; ++p)
      if (k < seg[p].size()) {
        const Segment& s = seg[p][k];
        req.push_back({p, s.dst_pe});
        rec.push_back({s.ca.c, s.ca.a, s.column | (s.z0 << 16)});
      }
    m.router_send_data(req, bytes_of(rec), sizeof(SegmentRecord), segment_wire_bytes, "segment_send");
    for (size_t i = 0; i < req.size(); ++i)
      got[req[i].dst_pe].push_back({rec[i].column_and_z, {rec[i].c, rec[i].a}});
  }
  return got;
}

} // namespace

std::vector<std::vector<ColumnCA>> precomposite_and_send(Machine& m, const Layout& L,
                                                         std::vector<std::vector<PendingSample>>& pending,
                                                         PrecompositeReport* rep, double termination) {
  const KernelCosts k = KernelCosts::from(m.spec());
  const uint32_t P = m.topology().pe_count();
  const uint32_t cols = L.sub[0] * L.sub[1];
  PrecompositeReport r;
  r.pieces_per_pe.assign(P, 0);
  r.sends_per_pe.assign(P, 0);
  r.sends_without_per_pe.assign(P, 0);
  std::vector<std::vector<Segment>> seg(P);
  std::vector<uint64_t> local_cycles(P, 0);
  for (uint32_t p = 0; p < P; ++p) {
    seg[p] = group_segments(pending[p], cols, termination, p, &r);
    // Grouping (a visit per sample) and compositing every sample locally.
    local_cycles[p] = (k.vp_loop_iteration + k.composite) * pending[p].size();
  }
  {
    const double t0 = m.now_s();
    m.compute(local_cycles, "precomposite_local");
    r.local_compositing_s = m.now_s() - t0;
  }
  auto got = send_segments(m, seg);
  std::vector<std::vector<ColumnCA>> col(P);
  std::vector<uint64_t> merge_cycles(P, 0);
  for (uint32_t p = 0; p < P; ++p) {
    col[p] = merge_segments(got[p], cols, termination);
    merge_cycles[p] = k.composite * got[p].size();
  }
  {
    // The merge at the receivers is compositing (its time is moved there);
    // the caller's rotation goes on after it.
    m.set_phase(phase::compositing);
    const double t0 = m.now_s();
    m.compute(merge_cycles, "precomposite_merge");
    r.merge_s = m.now_s() - t0;
    m.set_phase(phase::rotation);
  }
  summarise_pieces(L, r);
  if (rep)
    *rep = std::move(r);
  return col;
}

} // namespace pwsim
