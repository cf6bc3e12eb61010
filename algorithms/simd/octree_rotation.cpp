// The octree variants' rotation: node steps, dynamic balancing over the
// X-net, the samples' sends and exact node sampling (octree_frame.hpp).
#include "octree_frame.hpp"

#include <numeric>

namespace pwsim::octree_detail {

void OctreeFrame::rotate() {
  m_.set_phase(phase::rotation);
  const double t_rot = m_.now_s();
  build_shading_table(m_, k_, opt_);
  if (!opt_.precomposite) { // pre-compositing keeps its samples in pending_
    // Empty space sends nothing: small pages, so that a page no sample
    // lands on costs nothing. When the nodes' voxels (a sample each) are
    // half the slots or more nearly every page is written, and huge pages
    // save the faults (about 11 us a 4 KiB page here).
    uint64_t sent = 0;
    for (const PeNodes& n : pe_)
      for (const HeldNode& hn : n.held)
        sent += hn.node.voxels();
    const uint64_t slots = uint64_t{P_} * V_;
    ss_ = ZeroedBuffer<Voxel2>(slots, 2 * sent >= slots ? Pages::huge : Pages::small);
    ss_written_.assign(P_, 0);
  }
  pending_.resize(opt_.precomposite ? P_ : 0);
  const auto any_left = [&] {
    return std::any_of(pe_.begin(), pe_.end(), [](const PeNodes& n) { return n.has_node(); });
  };
  uint64_t steps = 0, most = 0; // node steps; the fullest PE's nodes (dynamic balancing may add some)
  for (const PeNodes& n : pe_)
    most = std::max<uint64_t>(most, n.left());
  while (any_left()) {
    if (variant_.balancing == Balancing::dynamic)
      dynamic_step();
    node_step();
    if (opt_.progress)
      opt_.progress(++steps, std::max(most, steps));
  }
  if (variant_.balancing == Balancing::dynamic)
    rep_.balance.time_s = dyn_time_;
  if (opt_.precomposite) {
    uint64_t pending_max = 0;
    for (const auto& l : pending_)
      pending_max = std::max<uint64_t>(pending_max, l.size() * pending_sample_bytes);
    if (pending_max != expected_pending_bytes_)
      throw std::logic_error("octree frame: pending samples differ from the memory check's");
    pre_col_ = precomposite_and_send(m_, L_, pending_, &r_.precomposite, opt_.early_termination);
    r_.precomposited = true;
  }
  r_.rotation_s = m_.now_s() - t_rot - r_.precomposite.merge_s;
  r_.congestion =
      r_.ideal_send_passes > 0 ? double(r_.sample_sends.passes) / double(r_.ideal_send_passes) - 1.0 : 0.0;
}

// Before a node step: one reduction finds whether any PE is idle; if so
// the counts cross the X-net (8 shifts), the idle PEs ask and the donors
// serve, direction by direction.
void OctreeFrame::dynamic_step() {
  const double t0 = m_.now_s();
  m_.acu_reduce(1, "lb_dynamic_any_idle");
  std::vector<uint32_t> left(P_);
  for (uint32_t p = 0; p < P_; ++p)
    left[p] = pe_[p].left();
  const DynamicStep step = plan_dynamic_step(left, nb_, bal_.dynamic_n);
  if (step.idle) {
    for (Dir d : all_dirs)
      m_.xnet_shift(d, 1, 4, {}, "lb_dynamic_counts");
    for (int d = 0; d < x_net_dirs; ++d) {
      const ServeResult& s = step.served[static_cast<size_t>(d)];
      rep_.balance.collisions += s.collisions;
      if (!s.gives.empty())
        carry_gives(d, s.gives);
    }
  }
  dyn_time_ += m_.now_s() - t0;
}

// The donors of direction `dir` send their nodes in one X-net shift back
// towards the requesters (the opposite direction), each record as long as
// the longest.
void OctreeFrame::carry_gives(int dir, const std::vector<NodeGive>& gives) {
  std::vector<uint8_t> sending(P_, 0);
  std::vector<std::pair<uint32_t, Packed>> moves;
  uint32_t wire = 1;
  for (const NodeGive& g : gives) {
    sending[g.donor] = 1;
    PeNodes& donor = pe_[g.donor];
    Packed pk;
    take_nodes(donor.held, donor.next + 1, g.count, !opt_.fetch_surrounding, filter_, pk);
    wire = std::max(wire, pk.wire_bytes);
    moves.push_back({g.requester, std::move(pk)});
  }
  const Dir back = all_dirs[static_cast<size_t>((dir + 4) % x_net_dirs)];
  std::vector<std::byte> rec(uint64_t{gives.size()} * wire);
  m_.xnet_shift_data(back, 1, sending, rec, wire, wire, "lb_dynamic");
  ++rep_.balance.transfers;
  for (auto& [req, pk] : moves) {
    rep_.balance.nodes_moved += pk.nodes.size();
    rep_.balance.bytes += pk.wire_bytes;
    for (auto& n : pk.nodes)
      pe_[req].held.push_back(std::move(n));
  }
}

// Node step: every PE with a node left samples its next node, then sends
// the sample to all the node's voxels' screen-space points (or keeps them
// for pre-compositing).
void OctreeFrame::node_step() {
  uint32_t max_k = 0;
  sample_nodes(&max_k);
  if (opt_.exact_node_sampling)
    sample_exact(max_k);
  if (opt_.precomposite)
    queue_pending(value_); // no per-step sends
  else
    send_samples(value_, max_k);
  for (const uint32_t p : act_)
    ++pe_[p].next;
}

// The samples of the active PEs' nodes into value_; *max_k = the largest
// node's voxels. The host's per-PE work goes in parts on the frame's team.
void OctreeFrame::sample_nodes(uint32_t* max_k) {
  act_.clear();
  cur_.clear();
  for (uint32_t p = 0; p < P_; ++p) {
    active_[p] = pe_[p].has_node();
    if (active_[p]) {
      act_.push_back(p);
      cur_.push_back(pe_[p].current());
      *max_k = std::max(*max_k, cur_.back().node.voxels());
    }
  }
  if (sp_.size() != P_) {
    sp_.resize(P_);
    own_.resize(P_);
    carried_.resize(P_);
    value_.one.resize(P_);
  }
  for (uint32_t p = 0; p < P_; ++p)
    own_[p].inside = own_[p].inside && active_[p]; // an idle PE fetches nothing
  const size_t least = std::max<size_t>(kNodeStepPartLeast, act_.size() / 8);
  for_parts(team_.get(), act_.size(), least, [this](size_t lo, size_t hi) {
    sample_node_points(static_cast<uint32_t>(lo), static_cast<uint32_t>(hi));
  });
  m_.compute_all(cyc_step_, active_, "node_visit");
  if (opt_.exact_node_sampling)
    return; // sample_exact samples every destination point
  const TapBlock& taps = gather_corners(m_, L_, blk_, own_, filter_, &r_.remote_fetches, gather_);
  m_.compute_all(sample_cycles(k_, opt_), active_, "resample");
  for_parts(team_.get(), act_.size(), least, [this, &taps](size_t lo, size_t hi) {
    constexpr size_t ahead = 8; // samples whose block rows are asked for before they are read
    for (size_t k = lo; k < hi; ++k) {
      if (k + ahead < hi && carried_[act_[k + ahead]])
        prefetch_region(blk_, L_, sp_[act_[k + ahead]], filter_);
      const uint32_t p = act_[k];
      value_.one[p] = carried_[p] ? sample_region(blk_, L_, cur_[k], sp_[p], filter_)
                                  : interpolate(sp_[p], taps.of(p), filter_);
    }
  });
}

// Active PEs act_[lo, hi): each node's sample point. Own nodes sample from
// the halo'd block (fetching beyond it); moved nodes from the voxels they
// brought where those suffice, else as own nodes do.
void OctreeFrame::sample_node_points(uint32_t lo, uint32_t hi) {
  constexpr uint32_t ahead = 8; // nodes whose assignment entry is asked for before it is read
  for (uint32_t k = lo; k < hi; ++k) {
    if (k + ahead < hi)
      prefetch_node_point(L_, asg_.ss_of_voxel, cur_[k + ahead]);
    const uint32_t p = act_[k];
    const HeldNode& hn = cur_[k];
    sp_[p] = node_sample_point(L_, R_, ctr_, asg_.ss_of_voxel, hn, filter_);
    carried_[p] = carried_holds(hn, sp_[p]);
    own_[p] = carried_[p] ? SamplePoint{} : sp_[p];
  }
}

void OctreeFrame::queue_pending(const NodeValues& value) {
  for (size_t k = 0; k < act_.size(); ++k) {
    const uint32_t p = act_[k];
    const HeldNode& hn = cur_[k];
    for (uint32_t v = 0; v < hn.node.voxels(); ++v) {
      const auto q = node_voxel(hn, v);
      const ScreenTarget t = screen_target(L_, asg_.ss_of_voxel, q[0], q[1], q[2]);
      pending_[p].push_back({t.pe, t.slot, value.of(p, v)});
    }
  }
}

// The sends: voxel v of every active PE's node, for v < the largest node.
// The targets are found first, for a run of voxel steps at a time (at most
// about a million), in parts of PEs on the frame's team. Voxel step v
// looks only at the PEs whose nodes have more than v voxels (live_, in
// act_'s order: the order of the requests).
void OctreeFrame::send_samples(const NodeValues& value, uint32_t max_k) {
  const size_t n = std::max<size_t>(act_.size(), 1);
  const auto run = static_cast<uint32_t>(std::clamp<size_t>((size_t{1} << 20) / n, 1, std::max(max_k, 1u)));
  live_.resize(act_.size());
  std::iota(live_.begin(), live_.end(), 0u);
  for (uint32_t v0 = 0; v0 < max_k; v0 += run) {
    const uint32_t v1 = std::min(max_k, v0 + run);
    find_targets(v0, v1);
    for (uint32_t v = v0; v < v1; ++v) {
      send_voxel_step(value, v, targets_.data() + size_t(v - v0) * act_.size());
      std::erase_if(live_, [&](uint32_t k) { return cur_[k].node.voxels() <= v + 1; });
    }
  }
}

void OctreeFrame::find_targets(uint32_t v0, uint32_t v1) {
  const size_t n = act_.size();
  targets_.resize(n * (v1 - v0));
  for_parts(team_.get(), n, std::max<size_t>(kNodeStepPartLeast, n / 8), [&](size_t lo, size_t hi) {
    for (size_t k = lo; k < hi; ++k) {
      const HeldNode& hn = cur_[k];
      for (uint32_t v = v0; v < std::min(v1, hn.node.voxels()); ++v) {
        const auto q = node_voxel(hn, v);
        targets_[size_t(v - v0) * n + k] = screen_target(L_, asg_.ss_of_voxel, q[0], q[1], q[2]);
      }
    }
  });
}

// Voxel step v: one router send of every active PE whose node has a v-th voxel.
void OctreeFrame::send_voxel_step(const NodeValues& value, uint32_t v, const ScreenTarget* targets) {
  std::vector<RouterRequest>& req = send_req_;
  std::vector<SampleRecord>& rec = send_rec_;
  req.clear();
  rec.clear();
  for (const uint32_t k : live_) {
    const uint32_t p = act_[k];
    const ScreenTarget t = targets[k];
    req.push_back({p, t.pe});
    const Voxel2& x = value.of(p, v);
    rec.push_back({x.i, x.a, t.slot});
  }
  const OpCounters sc =
      m_.router_send_data(req, bytes_of(rec), sizeof(SampleRecord), sample_wire_bytes, "sample_send");
  r_.sample_sends.messages += sc.messages;
  r_.sample_sends.bytes += sc.bytes;
  r_.sample_sends.passes += sc.passes;
  r_.ideal_send_passes += sc.conflict_free_passes; // the machine's, from its schedule
  for (size_t k = 0; k < req.size(); ++k) {
    ss_.data()[size_t{req[k].dst_pe} * V_ + rec[k].slot] = Voxel2{rec[k].opacity, rec[k].intensity};
    ss_written_[req[k].dst_pe] = 1;
  }
}

// Exact sampling: voxel step v of every active PE's node computes the
// reconstruction point of its v-th voxel's destination; a point whose
// voxels all lie in the node takes the node's value, any other is
// interpolated from the surrounding voxels (the halo'd block or the voxels
// a moved node carries, else fetched from the PEs holding them).
void OctreeFrame::sample_exact(uint32_t max_k) {
  NodeValues& value = value_;
  value.each.resize(P_);
  for (uint32_t p = 0; p < P_; ++p)
    value.each[p].assign(active_[p] ? pe_[p].current().node.voxels() : 0, Voxel2{0, 0});
  for (uint32_t v = 0; v < max_k; ++v)
    sample_exact_point(v, value);
}

void OctreeFrame::sample_exact_point(uint32_t v, NodeValues& value) {
  std::vector<uint8_t> on(P_, 0), interp(P_, 0), homog(P_, 0);
  std::vector<SamplePoint> sp(P_), need(P_);
  ExactSamplingReport& ex = rep_.exact_sampling;
  for (uint32_t p = 0; p < P_; ++p) {
    if (!active_[p] || v >= value.each[p].size())
      continue;
    const HeldNode& hn = pe_[p].current();
    on[p] = 1;
    sp[p] = node_voxel_sample_point(L_, R_, ctr_, asg_.ss_of_voxel, hn, v, filter_);
    if (!sp[p].inside || reads_only_node(sp[p], hn, filter_)) {
      homog[p] = sp[p].inside;
      value.each[p][v] = sp[p].inside ? node_value(blk_, L_, hn) : Voxel2{0, 0};
      ex.points_without_interpolation += homog[p];
      continue;
    }
    interp[p] = 1;
    ++ex.points_interpolated;
    ++not_within_[p];
    if (hn.carries_region && region_holds(hn, sp[p], filter_, L_.vol))
      value.each[p][v] = sample_region(blk_, L_, hn, sp[p], filter_);
    else
      need[p] = sp[p];
  }
  m_.compute_all(k_.transform, on, "exact_point");
  for (uint32_t p = 0; p < P_; ++p)
    if (need[p].inside && !corners_local(p, need[p]))
      ++ex.points_fetching;
  const double t0 = m_.now_s();
  const uint64_t ops0 = fetch_ops();
  uint64_t fetched = 0;
  const TapBlock& taps = gather_corners(m_, L_, blk_, need, filter_, &fetched, gather_);
  ex.fetch_s += m_.now_s() - t0;
  ex.fetch_operations += fetch_ops() - ops0;
  ex.voxels_fetched += fetched;
  r_.remote_fetches += fetched;
  if (std::any_of(interp.begin(), interp.end(), [](uint8_t x) { return x != 0; }))
    m_.compute_all(sample_cycles(k_, opt_), interp, "resample");
  if (std::any_of(homog.begin(), homog.end(), [](uint8_t x) { return x != 0; }))
    m_.compute_all(k_.memory_word, homog, "node_value");
  for (uint32_t p = 0; p < P_; ++p)
    if (need[p].inside)
      value.each[p][v] = interpolate(need[p], taps.of(p), filter_);
}

// Whether PE p's halo'd block holds every voxel the sample at sp reads.
bool OctreeFrame::corners_local(uint32_t p, const SamplePoint& sp) const {
  for (int k = 0; k < tap_count(filter_); ++k) {
    const auto q = tap_voxel(sp, filter_, k);
    if (in_volume(L_.vol, q) && !blk_[p].contains(q[0], q[1], q[2]))
      return false;
  }
  return true;
}

uint64_t OctreeFrame::fetch_ops() const {
  const auto& ops = m_.stats().per_op();
  const auto it = ops.find("neighbour_fetch");
  return it == ops.end() ? 0 : it->second.ops;
}

void OctreeFrame::finish_exact_report() {
  ExactSamplingReport& ex = rep_.exact_sampling;
  ex.epsilon = not_within_.empty() ? 0 : *std::max_element(not_within_.begin(), not_within_.end());
  ex.c_s = ex.fetch_operations ? ex.fetch_s / double(ex.fetch_operations) : 0.0;
  ex.estimate_4_epsilon_c_s = 4.0 * double(ex.epsilon) * ex.c_s;
}

} // namespace pwsim::octree_detail
