#include "octree_variants.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "errors.hpp"
#include "geometry.hpp"
#include "machine_kernels.hpp"

namespace pwsim {

namespace {

// Moves `count` nodes from the end of `from`'s list (only nodes it has not
// reached yet) to `to`, packing each node and its region into the record
// that crosses the network; returns the payload bytes. The regions sent are
// the ones rebuilt from the record at the receiver.
struct Packed {
  std::vector<HeldNode> nodes;
  uint32_t wire_bytes = 0;
};

Packed take_nodes(std::vector<HeldNode>& from, size_t keep_from, uint32_t count, const Classified& c) {
  Packed p;
  while (count > 0 && from.size() > keep_from) {
    HeldNode h = std::move(from.back());
    from.pop_back();
    if (h.region.empty())
      h.region = cut_region(c, h); // the donor reads the voxels around it from its halo'd block
    p.wire_bytes += octree_node_bytes + region_bytes_raw(h.node);
    p.nodes.push_back(std::move(h));
    --count;
  }
  return p;
}

} // namespace

FrameResult render_octree_variant(Machine& m, const Layout& L, const Volume& vol, const Classified& c,
                                  const Vec3& view_deg, const FrameOptions& opt, const OctreeVariant& variant,
                                  double threshold, const BalanceOptions& bal, OctreeReport* rep_out) {
  const Topology& topo = m.topology();
  const uint32_t P = topo.pe_count();
  const uint32_t V = L.voxels_per_pe();
  FrameResult r;
  OctreeReport rep;
  const int64_t h = std::min<int64_t>(opt.halo, std::min({L.sub[0], L.sub[1], L.sub[2]}));
  r.halo_used = static_cast<uint32_t>(h);
  r.schedule = "node order";
  const bool nearest = opt.filter == "nearest";

  // ---- Pre-processing: classification, halo, octree building.
  const double t_pre = m.now_s();
  m.compute_all(cycles_of(m, "cycles_classify") * V, {}, "classify");
  if (opt.shading)
    m.compute_all(cycles_of(m, "cycles_shade") * V * std::max<uint32_t>(1, opt.lights), {}, "shade");
  std::vector<LocalBlock> blk = exchange_halo(m, L, c, h);
  std::vector<std::vector<HeldNode>> held(P);
  OctreeOptions oo;
  oo.condensation = variant.condensation;
  oo.remove_empty = variant.remove_empty;
  oo.threshold = threshold;
  for (uint32_t p = 0; p < P; ++p) {
    const auto b = L.block_of_pe(p);
    const std::array<int64_t, 3> base{int64_t(b[0]) * L.sub[0], int64_t(b[1]) * L.sub[1], int64_t(b[2]) * L.sub[2]};
    for (const auto& n : build_octree(quantise_block(vol, L, p), L.sub, oo))
      held[p].push_back({n, {base[0] + n.origin[0], base[1] + n.origin[1], base[2] + n.origin[2]}, {}});
    rep.nodes_total += held[p].size();
  }
  // Building visits every voxel once (the sort and merge of the paper).
  m.compute_all(cycles_of(m, "cycles_octree_node_visit") * V, {}, "octree_build");
  rep.nodes_per_pe_before.resize(P);
  for (uint32_t p = 0; p < P; ++p)
    rep.nodes_per_pe_before[p] = static_cast<uint32_t>(held[p].size());
  rep.max_per_pe_before = *std::max_element(rep.nodes_per_pe_before.begin(), rep.nodes_per_pe_before.end());
  r.preprocessing_s = m.now_s() - t_pre;

  // ---- Static load balancing (apart from the frame, as in the paper).
  if (variant.balancing == Balancing::static_slack) {
    const double t_lb = m.now_s();
    const double target = static_cast<double>(rep.nodes_total) / P;
    const auto cap = static_cast<size_t>(std::ceil(target));
    for (;;) {
      m.acu_reduce(1, "lb_reduce"); // the PE with the most nodes
      m.acu_reduce(1, "lb_reduce"); // and the one with the fewest
      size_t pmax = 0, pmin = 0;
      for (uint32_t p = 1; p < P; ++p) {
        if (held[p].size() > held[pmax].size())
          pmax = p;
        if (held[p].size() < held[pmin].size())
          pmin = p;
      }
      const size_t most = held[pmax].size(), fewest = held[pmin].size();
      ++rep.balance.iterations;
      if (most <= cap || most - fewest <= 1)
        break; // the maximum cannot drop further
      const size_t diff = most - fewest;
      size_t amount = diff > bal.slack ? bal.slack : static_cast<size_t>(std::floor(most - target));
      amount = std::clamp<size_t>(amount, 1, diff / 2);
      Packed pk = take_nodes(held[pmax], 0, static_cast<uint32_t>(amount), c);
      std::vector<std::byte> wire(pk.wire_bytes);
      const RouterRequest req{static_cast<uint32_t>(pmax), static_cast<uint32_t>(pmin)};
      const OpCounters oc = m.router_send_data({&req, 1}, wire, pk.wire_bytes, pk.wire_bytes, "lb_static");
      rep.balance.collisions += oc.collisions;
      rep.balance.nodes_moved += pk.nodes.size();
      rep.balance.bytes += pk.wire_bytes;
      ++rep.balance.transfers;
      std::vector<uint64_t> unpack(P, 0); // the receiver classifies the voxels that came with the nodes
      unpack[pmin] = cycles_of(m, "cycles_classify") * pk.wire_bytes;
      m.compute(unpack, "lb_unpack");
      for (auto& n : pk.nodes)
        held[pmin].push_back(std::move(n));
    }
    rep.balance.time_s = m.now_s() - t_lb;
  }

  // ---- Rotation: node steps.
  const double t_rot = m.now_s();
  const Assignment asg = make_assignment(L.vol, view_deg);
  r.paired_voxels = asg.paired;
  const Mat3 R = rotation_matrix(view_deg);
  const Vec3 ctr = volume_centre(L.vol);
  std::vector<std::vector<SampleRecord>> ss(P, std::vector<SampleRecord>(V, SampleRecord{0, 0, 0}));
  const uint64_t cyc_step =
      cycles_of(m, "cycles_vp_loop_iteration") + cycles_of(m, "cycles_transform") + cycles_of(m, "cycles_octree_node_visit");
  const uint64_t cyc_sample = cycles_of(m, nearest ? "cycles_nearest_sample" : "cycles_trilinear_sample");
  std::vector<size_t> next(P, 0);
  std::vector<SamplePoint> sp(P);
  std::vector<uint8_t> active(P);
  std::vector<Voxel2> value(P);
  std::vector<std::vector<PendingSample>> pending(opt.precomposite ? P : 0);
  const auto any_left = [&] {
    for (uint32_t p = 0; p < P; ++p)
      if (next[p] < held[p].size())
        return true;
    return false;
  };
  double dyn_time = 0;
  while (any_left()) {
    if (variant.balancing == Balancing::dynamic) {
      const double t0 = m.now_s();
      m.acu_reduce(1, "lb_dynamic_any_idle");
      std::vector<uint32_t> left(P);
      bool idle = false;
      for (uint32_t p = 0; p < P; ++p) {
        left[p] = static_cast<uint32_t>(held[p].size() - next[p]);
        idle |= left[p] == 0;
      }
      if (idle) {
        for (Dir d : all_dirs)
          m.xnet_shift(d, 1, 4, {}, "lb_dynamic_counts");
        // Each idle PE picks its neighbour with the most nodes left.
        std::array<std::vector<std::pair<uint32_t, uint32_t>>, 8> asks; // per direction of the donor: (requester, want)
        for (uint32_t p = 0; p < P; ++p) {
          if (left[p] != 0)
            continue;
          int best = -1;
          uint32_t most = 1;
          for (int d = 0; d < 8; ++d) {
            const uint32_t q = topo.neighbour(p, all_dirs[d]);
            if (left[q] > most) {
              most = left[q];
              best = d;
            }
          }
          if (best < 0)
            continue;
          asks[best].push_back({p, std::min(bal.dynamic_n, most - 1)});
        }
        // Donors serve in direction order; data moves over the X-net from
        // the donor back towards the requester (the opposite direction).
        for (int d = 0; d < 8; ++d) {
          if (asks[d].empty())
            continue;
          std::vector<uint8_t> sending(P, 0);
          std::vector<std::pair<uint32_t, Packed>> moves;
          uint32_t wire = 1;
          for (const auto& [req, want] : asks[d]) {
            const uint32_t donor = topo.neighbour(req, all_dirs[d]);
            const uint32_t can = static_cast<uint32_t>(held[donor].size() - next[donor]);
            const uint32_t give = std::min(want, can > 1 ? can - 1 : 0u);
            if (give < want)
              ++rep.balance.collisions; // drained by an earlier requester this step
            if (give == 0 || sending[donor])
              continue;
            sending[donor] = 1;
            Packed pk = take_nodes(held[donor], next[donor] + 1, give, c);
            wire = std::max(wire, pk.wire_bytes);
            moves.push_back({req, std::move(pk)});
          }
          if (moves.empty())
            continue;
          const Dir back = all_dirs[(d + 4) % 8];
          std::vector<std::byte> rec;
          uint32_t senders = 0;
          for (uint32_t p = 0; p < P; ++p)
            senders += sending[p];
          rec.resize(uint64_t{senders} * wire);
          m.xnet_shift_data(back, 1, sending, rec, wire, wire, "lb_dynamic");
          ++rep.balance.transfers;
          for (auto& [req, pk] : moves) {
            rep.balance.nodes_moved += pk.nodes.size();
            rep.balance.bytes += pk.wire_bytes;
            for (auto& n : pk.nodes)
              held[req].push_back(std::move(n));
          }
        }
      }
      dyn_time += m.now_s() - t0;
    }
    // One node step.
    uint32_t max_k = 0;
    std::vector<uint32_t> local;
    for (uint32_t p = 0; p < P; ++p) {
      active[p] = next[p] < held[p].size();
      sp[p] = SamplePoint{};
      if (!active[p])
        continue;
      const HeldNode& hn = held[p][next[p]];
      sp[p] = node_sample_point(L, R, ctr, hn, nearest);
      max_k = std::max(max_k, hn.node.voxels());
    }
    m.compute_all(cyc_step, active, "node_visit");
    // Own nodes sample from the halo'd block (fetching beyond it); moved
    // nodes from the voxels they brought.
    std::vector<SamplePoint> own(P);
    for (uint32_t p = 0; p < P; ++p)
      if (active[p] && held[p][next[p]].region.empty())
        own[p] = sp[p];
    const auto corners = gather_corners(m, L, blk, own, nearest, &r.remote_fetches);
    m.compute_all(cyc_sample, active, "resample");
    for (uint32_t p = 0; p < P; ++p) {
      if (!active[p])
        continue;
      const HeldNode& hn = held[p][next[p]];
      if (hn.region.empty()) {
        value[p] = interpolate(sp[p], corners[p], nearest);
        continue;
      }
      value[p] = sample_region(hn, sp[p], nearest);
    }
    if (opt.precomposite) {
      for (uint32_t p = 0; p < P; ++p) {
        if (!active[p])
          continue;
        const HeldNode& hn = held[p][next[p]];
        for (uint32_t v = 0; v < hn.node.voxels(); ++v) {
          const auto q = node_voxel(hn, v);
          const ScreenTarget t = screen_target(L, asg.ss_of_voxel, q[0], q[1], q[2]);
          pending[p].push_back({t.pe, t.slot, value[p]});
        }
      }
      max_k = 0; // no per-step sends
    }
    // The sends: voxel v of every active PE's node, for v < the largest node.
    for (uint32_t v = 0; v < max_k; ++v) {
      std::vector<RouterRequest> req;
      std::vector<SampleRecord> rec;
      for (uint32_t p = 0; p < P; ++p) {
        if (!active[p])
          continue;
        const HeldNode& hn = held[p][next[p]];
        if (v >= hn.node.voxels())
          continue;
        const auto q = node_voxel(hn, v);
        const ScreenTarget t = screen_target(L, asg.ss_of_voxel, q[0], q[1], q[2]);
        req.push_back({p, t.pe});
        rec.push_back({value[p].i, value[p].a, t.slot});
      }
      const OpCounters sc =
          m.router_send_data(req, bytes_of(rec), sizeof(SampleRecord), sample_wire_bytes, "sample_send");
      r.sample_sends.messages += sc.messages;
      r.sample_sends.bytes += sc.bytes;
      r.sample_sends.passes += sc.passes;
      r.ideal_send_passes += conflict_free_passes(topo, req);
      for (size_t k = 0; k < req.size(); ++k)
        ss[req[k].dst_pe][rec[k].slot] = rec[k];
    }
    for (uint32_t p = 0; p < P; ++p)
      if (active[p])
        ++next[p];
  }
  if (variant.balancing == Balancing::dynamic)
    rep.balance.time_s = dyn_time;
  std::vector<std::vector<ColumnCA>> pre_col;
  if (opt.precomposite) {
    pre_col = precomposite_and_send(m, L, pending, &r.precomposite, opt.early_termination);
    r.precomposited = true;
  }
  r.rotation_s = m.now_s() - t_rot - r.precomposite.merge_s;
  r.congestion = r.ideal_send_passes > 0 ? double(r.sample_sends.passes) / double(r.ideal_send_passes) - 1.0 : 0.0;

  rep.nodes_per_pe_after.resize(P);
  for (uint32_t p = 0; p < P; ++p) {
    rep.nodes_per_pe_after[p] = static_cast<uint32_t>(held[p].size());
    uint64_t bytes = uint64_t{octree_node_bytes} * held[p].size();
    for (const auto& hn : held[p]) {
      rep.largest_node_voxels = std::max(rep.largest_node_voxels, hn.node.voxels());
      bytes += hn.region.empty() ? 0 : region_bytes_raw(hn.node);
    }
    rep.octree_bytes_max = std::max(rep.octree_bytes_max, bytes);
  }
  rep.max_per_pe_after = *std::max_element(rep.nodes_per_pe_after.begin(), rep.nodes_per_pe_after.end());
  {
    uint64_t pending_max = 0;
    for (const auto& l : pending)
      pending_max = std::max<uint64_t>(pending_max, l.size() * 12);
    const MemoryUse mu = frame_memory(L, h, c.byte_valued, rep.octree_bytes_max + pending_max);
    r.pe_memory_bytes = mu.total();
    check_memory(m, mu, "variant " + variant.name + (opt.precomposite ? " with pre-compositing" : ""));
  }

  // ---- Compositing.
  const double t_comp = m.now_s();
  r.image = opt.precomposite ? composite_tree(m, L, pre_col, opt.early_termination) : composite_frame(m, L, ss, opt.early_termination);
  r.compositing_s = m.now_s() - t_comp + r.precomposite.merge_s;
  if (rep_out)
    *rep_out = std::move(rep);
  return r;
}

} // namespace pwsim
