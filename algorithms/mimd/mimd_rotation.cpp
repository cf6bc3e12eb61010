// The MIMD frame's rotation: each PE's work loop over its own items, work
// stealing from the others' tails, sampling, and the buffered sends of
// the samples to their screen-space PEs (mimd_frame.hpp).
#include "mimd_frame.hpp"

namespace pwsim::mimd_detail {

uint64_t Frame::item_cycles(const HeldNode& it) const {
  const uint64_t base = cost.vp_loop_iteration + cost.transform + sample_cycles + 3 * cost.memory_word;
  if (!octree())
    return base; // a voxel: its screen point, its sample, its record
  if (options.exact_node_sampling) // at most: every voxel's point interpolated
    return cost.vp_loop_iteration + cost.octree_node_visit +
           uint64_t{it.node.voxels()} * (cost.transform + sample_cycles + 3 * cost.memory_word);
  // A node: its visit and sample, then each voxel's screen point and record.
  return base - 3 * cost.memory_word + cost.octree_node_visit +
         uint64_t{it.node.voxels()} * (cost.transform + 3 * cost.memory_word);
}

uint64_t Frame::process(uint32_t p, const HeldNode& it, Outbox& out) {
  const uint64_t cyc = item_cycles(it);
  if (!octree()) {
    // Variant 0: the voxel computes its assigned screen point.
    const auto q = it.origin;
    const Dims& dims = layout.vol;
    const uint32_t s = assignment.ss_of_voxel[linear_index(dims, uint32_t(q[0]), uint32_t(q[1]), uint32_t(q[2]))];
    const ScreenTarget only = target_of_point(layout, s);
    const SamplePoint sp = destination_sample_point(layout, rotation, centre, s, filter);
    if (precompositing() && !sp.inside) {
      out.zero(only.pe); // zero by geometry: it joins no segment (as on the SIMD machine)
      return cyc;
    }
    const Voxel2 v = sample_held(p, it, sp);
    out.add(only.pe, {v.i, v.a, only.slot});
    return cyc;
  }
  if (options.exact_node_sampling)
    return process_exact(p, it, out);
  const Voxel2 v = sample_held(p, it, node_sample_point(layout, rotation, centre, assignment.ss_of_voxel, it, filter));
  for (uint32_t k = 0; k < it.node.voxels(); ++k) {
    const auto q = node_voxel(it, k);
    const ScreenTarget t = screen_target(layout, assignment.ss_of_voxel, q[0], q[1], q[2]);
    out.add(t.pe, {v.i, v.a, t.slot});
  }
  return cyc;
}

uint64_t Frame::process_exact(uint32_t p, const HeldNode& it, Outbox& out) {
  ExactSamplingReport& ex = report.nodes.exact_sampling;
  uint64_t cyc = cost.vp_loop_iteration + cost.octree_node_visit;
  for (uint32_t k = 0; k < it.node.voxels(); ++k) {
    const SamplePoint sp = node_voxel_sample_point(layout, rotation, centre, assignment.ss_of_voxel, it, k, filter);
    cyc += cost.transform + 3 * cost.memory_word; // its point, then its record
    Voxel2 v{0, 0};
    if (sp.inside && reads_only_node(sp, it, filter)) {
      v = node_value(classified, it);
      cyc += cost.memory_word;
      ++ex.points_without_interpolation;
    } else if (sp.inside) {
      const uint64_t fetched0 = report.remote_fetches;
      const double t0 = machine.now_s();
      v = sample_held(p, it, sp);
      cyc += sample_cycles;
      ++ex.points_interpolated;
      ++pe[p].not_within;
      if (report.remote_fetches > fetched0) {
        ++ex.points_fetching;
        ex.voxels_fetched += report.remote_fetches - fetched0;
        ex.fetch_operations += report.remote_fetches - fetched0; // one remote get a voxel
        ex.fetch_s += machine.now_s() - t0;
      }
    }
    const auto q = node_voxel(it, k);
    const ScreenTarget t = screen_target(layout, assignment.ss_of_voxel, q[0], q[1], q[2]);
    out.add(t.pe, {v.i, v.a, t.slot});
  }
  return cyc;
}

Voxel2 Frame::sample_held(uint32_t p, const HeldNode& it, const SamplePoint& sp) {
  // A moved node reads the voxels it carries; what they lack (a one-voxel
  // node's destination may lie further out) as an own node does.
  if (it.carries_region && region_holds(it, sp, filter, layout.vol))
    return sample_region(classified, it, sp, filter);
  if (!sp.inside)
    return {0, 0};
  const Dims& dims = layout.vol;
  std::array<Voxel2, max_taps> corner{};
  for (int k = 0; k < tap_count(filter); ++k) {
    const auto q = tap_voxel(sp, filter, k);
    if (!in_volume(dims, q))
      continue; // outside the volume: reads 0
    const int64_t x = q[0], y = q[1], z = q[2];
    if (blocks[p].contains(x, y, z)) {
      corner[k] = blocks[p].at(x, y, z);
      continue;
    }
    // Beyond the halo: a remote get from the owner.
    const uint64_t gi = linear_index(classified.dims, uint32_t(x), uint32_t(y), uint32_t(z));
    machine.round_trip(p, layout.pe_of_point(uint32_t(x), uint32_t(y), uint32_t(z)), sizeof(Voxel2), nullptr,
                       "neighbour_fetch");
    corner[k] = {classified.opacity[gi], classified.intensity[gi]};
    ++report.remote_fetches;
  }
  return interpolate(sp, corner, filter);
}

void Frame::flush(uint32_t p, Outbox::Dest& d, PendingSends& sends) {
  auto& buf = d.buffer;
  if (buf.empty())
    return;
  auto pk = std::make_unique<Packet>();
  pk->data.resize(buf.size() * sizeof(SampleRecord));
  std::memcpy(pk->data.data(), buf.data(), pk->data.size());
  const uint64_t wire = buf.size() * uint64_t{sample_wire_bytes};
  report.sample_messages += 1;
  report.sample_bytes += wire;
  report.sample_records += buf.size();
  machine.put(p, d.pe, box_samples, std::move(pk), wire, "sample_send", sends);
  buf.clear();
}

void Frame::count_plain(Outbox::Dest& d) {
  const uint32_t n = d.plain;
  if (n == 0)
    return;
  report.messages_without += 1;
  report.bytes_without += n * uint64_t{sample_wire_bytes};
  report.records_without += n;
  d.plain = 0;
}

void Frame::run_items(uint32_t p, const std::vector<HeldNode>& list, uint32_t from, uint32_t to, Outbox& out) {
  uint64_t cyc = 0;
  for (uint32_t i = from; i < to; ++i) {
    cyc += process(p, list[i], out);
    ++pe[p].items_done;
  }
  machine.compute(p, cyc, "rotation");
  // The buffers that reached flush_records, in destination order (with
  // pre-compositing nothing is sent before the rotation's end: counted only).
  for (const uint32_t i : out.in_pe_order(false)) {
    if (precompositing())
      count_plain(out.dests[i]);
    else
      flush(p, out.dests[i], out.sends);
  }
}

void Frame::send_segments(uint32_t p, Outbox& out) {
  const double t0 = machine.now_s();
  std::vector<PendingSample> pend;
  size_t kept = 0;
  for (const auto& d : out.dests)
    kept += d.buffer.size();
  pend.reserve(kept);
  for (const uint32_t i : out.in_pe_order(true)) {
    Outbox::Dest& d = out.dests[i];
    for (const SampleRecord& r : d.buffer)
      pend.push_back({d.pe, r.slot, {r.opacity, r.intensity}});
    std::vector<SampleRecord>().swap(d.buffer);
  }
  const uint32_t cols = layout.sub[0] * layout.sub[1];
  const std::vector<Segment> seg = group_segments(pend, cols, options.early_termination, p, &precomposite);
  // Grouping (a visit per sample) and compositing every sample, as on the SIMD machine.
  machine.compute(p, (cost.vp_loop_iteration + cost.composite) * uint64_t{kept}, "precomposite_local");
  pe[p].precomposite_s = machine.now_s() - t0;
  // The segments are sorted by destination: one message to each.
  for (size_t i = 0; i < seg.size();) {
    size_t j = i;
    while (j < seg.size() && seg[j].dst_pe == seg[i].dst_pe)
      ++j;
    auto pk = std::make_unique<Packet>();
    pk->data.resize((j - i) * sizeof(SegmentRecord));
    for (size_t k = i; k < j; ++k) {
      const SegmentRecord rec{seg[k].ca.c, seg[k].ca.a, seg[k].column | (seg[k].z0 << 16)};
      std::memcpy(pk->data.data() + (k - i) * sizeof(SegmentRecord), &rec, sizeof rec);
    }
    const uint64_t wire = (j - i) * uint64_t{segment_wire_bytes};
    report.segment_messages += 1;
    report.segment_bytes += wire;
    machine.put(p, seg[i].dst_pe, box_samples, std::move(pk), wire, "segment_send", out.sends);
    i = j;
  }
}

void Frame::rotate(uint32_t p) {
  if (options.table_shading) // every PE builds the frame's lighting table
    machine.compute(p, cost.shade_table_entry * options.shading_table_entries * std::max<uint32_t>(1, options.lights),
                    "shading_table");
  const double busy0 = machine.pe_stats()[p].compute_s;
  Outbox out(mimd.flush_records, precompositing());
  take_own_work(p, out);
  if (balancing(Balancing::dynamic) && pes > 1)
    steal_work(p, out);
  if (precompositing()) {
    for (const uint32_t i : out.in_pe_order(true))
      count_plain(out.dests[i]);
    precomposite_zeros += out.geometric_zeros;
    send_segments(p, out);
  } else {
    for (const uint32_t i : out.in_pe_order(true))
      flush(p, out.dests[i], out.sends);
  }
  pe[p].busy_s = machine.pe_stats()[p].compute_s - busy0;
  pe[p].done_at_s = machine.now_s();
  machine.wait_sends(p, out.sends);
}

void Frame::take_own_work(uint32_t p, Outbox& out) {
  // own_chunk items per local fetch-and-increment.
  for (;;) {
    machine.compute(p, cost.atomic_local, "work_counter");
    const uint32_t from = pe[p].head;
    const uint32_t to = std::min(pe[p].tail, from + std::max<uint32_t>(1, mimd.own_chunk));
    if (from >= to)
      break;
    pe[p].head = to;
    run_items(p, pe[p].work, from, to, out);
  }
}

void Frame::steal_work(uint32_t p, Outbox& out) {
  VictimChoice victims(mimd.seed, p, pes); // work_stealing.hpp
  uint32_t failures = 0;
  while (failures < mimd.steal_attempts) {
    const uint32_t v = victims.next();
    const auto [from, to] = reserve_steal(p, v);
    if (from == to) {
      ++failures;
      ++report.failed_probes;
      victims.failed();
      continue;
    }
    failures = 0;
    victims.succeeded(v);
    const std::vector<HeldNode> got = fetch_stolen(p, v, from, to);
    run_items(p, got, 0, static_cast<uint32_t>(got.size()), out);
  }
}

std::pair<uint32_t, uint32_t> Frame::reserve_steal(uint32_t p, uint32_t v) {
  uint32_t from = 0, to = 0;
  machine.round_trip(p, v, request_bytes,
                     [&] {
                       PeState& victim = pe[v];
                       const uint32_t avail = victim.tail > victim.head ? victim.tail - victim.head : 0;
                       const uint32_t k = steal_size(avail, mimd.steal_chunk);
                       if (k == 0)
                         return; // the victim keeps its last item
                       to = victim.tail;
                       from = to - k;
                       victim.tail = from;
                     },
                     "steal_reserve");
  return {from, to};
}

std::vector<HeldNode> Frame::fetch_stolen(uint32_t p, uint32_t v, uint32_t from, uint32_t to) {
  std::vector<HeldNode> got;
  uint64_t wire = 0;
  for (uint32_t i = from; i < to; ++i) {
    HeldNode hn = pe[v].work[i];
    carry_region(hn); // read from the victim's halo'd block
    wire += moved_node_bytes(hn);
    got.push_back(std::move(hn));
  }
  machine.round_trip(p, v, wire, nullptr, "steal_get");
  machine.compute(p, classify_moved_cycles() * got.size(), "steal_unpack");
  ++report.steals;
  report.items_stolen += got.size();
  report.steal_bytes += wire;
  return got;
}

void Frame::merge_received(uint32_t p) {
  // All delivered: the barrier came after every PE's sends.
  std::vector<std::pair<uint32_t, ColumnCA>> got;
  while (machine.ready(p, box_samples)) {
    auto pk = machine.get(p, box_samples);
    const size_t n = pk->data.size() / sizeof(SegmentRecord);
    for (size_t k = 0; k < n; ++k) {
      SegmentRecord rec;
      std::memcpy(&rec, pk->data.data() + k * sizeof(SegmentRecord), sizeof rec);
      got.push_back({rec.column_and_z, {rec.c, rec.a}});
    }
    machine.compute(p, cost.memory_word * 3 * n, "segment_unpack");
  }
  const double t0 = machine.now_s();
  pe[p].columns = merge_segments(got, layout.sub[0] * layout.sub[1], options.early_termination);
  machine.compute(p, cost.composite * got.size(), "precomposite_merge");
  pe[p].merge_s = machine.now_s() - t0;
}

void Frame::receive_samples(uint32_t p) {
  // All delivered: the barrier came after every PE's sends.
  while (machine.ready(p, box_samples)) {
    auto pk = machine.get(p, box_samples);
    const size_t n = pk->data.size() / sizeof(SampleRecord);
    std::vector<SampleRecord> rec(n);
    std::memcpy(rec.data(), pk->data.data(), pk->data.size());
    for (const auto& r : rec)
      pe[p].samples[r.slot] = r;
    machine.compute(p, cost.memory_word * 3 * n, "sample_unpack");
  }
}


} // namespace pwsim::mimd_detail
