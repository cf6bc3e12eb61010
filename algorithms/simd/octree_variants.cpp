#include "octree_frame.hpp"

#include <numeric>
#include <system_error>

namespace pwsim {

namespace octree_detail {

void take_nodes(std::vector<HeldNode>& from, size_t keep_from, uint32_t count, bool carry, Filter f, Packed& out) {
  out.nodes.clear();
  out.wire_bytes = 0;
  while (count > 0 && from.size() > keep_from) {
    HeldNode h = std::move(from.back());
    from.pop_back();
    if (!h.carries_region && carry)
      carry_region(h, f); // the donor reads the voxels around it from its halo'd block
    out.wire_bytes += octree_node_bytes + (carry ? region_bytes_raw(h.node, f) : 0);
    out.nodes.push_back(std::move(h));
    --count;
  }
}

FrameTeam::FrameTeam(unsigned threads) {
  for (unsigned t = 1; t < threads; ++t) {
    try {
      helpers_.emplace_back([this] { team_.help(); });
    } catch (const std::system_error&) {
      break; // no thread to be had: fewer helpers (the results are the same)
    }
  }
}

FrameTeam::~FrameTeam() {
  team_.close();
  for (std::thread& t : helpers_)
    t.join();
}

OctreeFrame::OctreeFrame(Machine& m, const FrameScene& scene, const OctreeVariant& variant,
                         const BalanceOptions& bal, const OctreeStore* store)
    : m_(m), topo_(m.topology()), L_(scene.layout), vol_(scene.volume), c_(scene.classified),
      view_deg_(scene.view_deg), opt_(scene.options), variant_(variant), threshold_(scene.threshold), bal_(bal),
      store_(store), k_(KernelCosts::from(m.spec())), P_(topo_.pe_count()), V_(L_.voxels_per_pe()),
      h_(frame_halo(opt_, L_)), filter_(opt_.filter),
      nb_([this](uint32_t p, int d) { return topo_.neighbour(p, all_dirs[static_cast<size_t>(d)]); }),
      team_(std::max(1u, opt_.host_threads)), pe_(P_), active_(P_), not_within_(P_, 0) {
  r_.halo_used = static_cast<uint32_t>(h_);
  r_.schedule = opt_.nodes_by_size ? "node order, largest first" : "node order";
  R_ = rotation_matrix(view_deg_);
  ctr_ = volume_centre(L_.vol);
  rep_.exact = opt_.exact_node_sampling;
  cyc_step_ = k_.vp_loop_iteration + k_.transform + k_.octree_node_visit;
  // A send step of the SIMD router: every cluster's channel serves its PEs
  // in turn, each pass a circuit set-up and the record at the channel's
  // bandwidth (both from the platform file).
  const double record_cycles = m.clock_hz() * sample_wire_bytes / m.channel_out(0).bandwidth_Bps;
  send_cycles_ = uint64_t{topo_.pes_per_cluster()} *
                 static_cast<uint64_t>(std::llround(m.spec().params().router_setup_cycles + record_cycles));
}

// The host's work is in the order that lets the inputs go early (the
// octrees first, then the volume's voxels are freed, then the blocks, then
// the classified volume is freed, then the view's assignment), the
// machine's in the program's (classification and halo exchange, then the
// octrees): the host's parts read none of the machine's results.
void OctreeFrame::preprocess() {
  m_.set_phase(phase::preprocessing);
  const double t_pre = m_.now_s();
  const bool keep = keeps_exact_voxels();
  if (keep)
    assign_view(); // exact sampling keeps voxels by their destinations
  build_octrees();
  if (opt_.volume_read)
    opt_.volume_read();
  blk_ = classify_and_exchange(m_, L_, c_, k_, opt_, h_);
  // Exact sampling keeps every voxel whose destination's reconstruction
  // reads a voxel of non-zero opacity (each PE: one transform and a read per filter tap, a voxel).
  if (keep)
    m_.compute_all((k_.transform + uint64_t(tap_count(filter_)) * k_.memory_word) * V_, {}, "exact_keep_flags");
  // Building visits every voxel once (the sort and merge of the paper).
  m_.compute_all(k_.octree_node_visit * V_, {}, "octree_build");
  if (opt_.classified_read)
    opt_.classified_read(); // the rotation reads the blocks (moved nodes' voxels: their owners')
  if (!keep)
    assign_view();
  rep_.nodes_per_pe_before.resize(P_);
  for (uint32_t p = 0; p < P_; ++p)
    rep_.nodes_per_pe_before[p] = static_cast<uint32_t>(pe_[p].held.size());
  rep_.max_per_pe_before = *std::max_element(rep_.nodes_per_pe_before.begin(), rep_.nodes_per_pe_before.end());
  r_.preprocessing_s = m_.now_s() - t_pre;
}

// Each PE's octree: from the run's store when it holds this setting's
// (OctreeStore), built here otherwise. Each PE's is its own: the PEs go in
// parts on the frame's team (a million voxels or more a part).
// Host work only (preprocess charges its cycles).
void OctreeFrame::build_octrees() {
  const bool keep = keeps_exact_voxels();
  const auto* stored = store_ ? store_->find(vol_, L_, variant_, threshold_) : nullptr;
  std::vector<uint64_t> rule_nodes(keep ? P_ : 0); // exact: the nodes without the kept voxels, per PE
  const size_t least = std::max<size_t>(1, kHostPartLeast / std::max(V_, 1u));
  for_parts(team_.get(), P_, least, [&](size_t lo, size_t hi) {
    std::vector<uint8_t> flags;
    for (auto p = static_cast<uint32_t>(lo); p < hi; ++p) {
      if (!keep) {
        pe_[p].held = held_nodes(stored ? (*stored)[p] : pe_octree(vol_, L_, p, variant_, threshold_), L_, p);
        continue;
      }
      const std::vector<uint8_t> values = quantise_block(vol_, L_, p);
      OctreeOptions oo = octree_options(variant_, threshold_);
      rule_nodes[p] = stored ? (*stored)[p].size() : build_octree(values, L_.sub, oo).size();
      flags = exact_keep_flags(L_, c_, R_, ctr_, asg_.ss_of_voxel, p, filter_);
      oo.keep = &flags;
      pe_[p].held = held_nodes(build_octree(values, L_.sub, oo), L_, p);
    }
  });
  for (uint32_t p = 0; p < P_; ++p) {
    rep_.nodes_total += pe_[p].held.size();
    if (keep)
      rep_.exact_sampling.nodes_threshold_rule += rule_nodes[p];
  }
}

// The view's assignment (host work: no simulated time; the same for any team).
void OctreeFrame::assign_view() {
  asg_ = make_assignment(L_.vol, view_deg_, false, team_.get());
  r_.paired_voxels = asg_.paired;
}

void OctreeFrame::balance_static() {
  m_.set_phase(phase::load_balancing);
  const double t_lb = m_.now_s();
  std::vector<uint32_t> counts(P_);
  for (uint32_t p = 0; p < P_; ++p)
    counts[p] = static_cast<uint32_t>(pe_[p].held.size());
  const StaticPlan plan = plan_static_balance(std::move(counts), bal_.slack);
  for (uint64_t i = 0; i < plan.iterations; ++i) {
    m_.acu_reduce(1, "lb_reduce"); // the PE with the most nodes
    m_.acu_reduce(1, "lb_reduce"); // and the one with the fewest
    if (i < plan.moves.size())
      move_static(plan.moves[i]);
  }
  rep_.balance.iterations = plan.iterations;
  rep_.balance.time_s = m_.now_s() - t_lb;
}

// The rotation's predicted cycles for a node: its node step (loop,
// transform, visit, one sample) and one router send step per voxel.
uint64_t OctreeFrame::predicted_cycles(const HeldNode& hn) const {
  return cyc_step_ + sample_cycles(k_, opt_) + uint64_t{hn.node.voxels()} * send_cycles_;
}

void OctreeFrame::balance_static_by_work() {
  m_.set_phase(phase::load_balancing);
  const double t_lb = m_.now_s();
  std::vector<uint64_t> load(P_, 0);
  std::vector<std::vector<uint64_t>> weights(P_);
  for (uint32_t p = 0; p < P_; ++p)
    for (const HeldNode& hn : pe_[p].held) {
      weights[p].push_back(predicted_cycles(hn));
      load[p] += weights[p].back();
    }
  m_.compute_all(k_.memory_word * V_, {}, "lb_predict"); // each PE sums its nodes' predicted cycles
  m_.acu_reduce(P_, "lb_gather");                         // the ACU reads every PE's load
  const std::vector<BalanceMove> plan = plan_balance(load);
  for (uint32_t p = 0; p < P_; ++p) {
    const DonorMoves moves = donor_moves(plan, p, weights[p]);
    for (size_t i = 0; i < moves.to.size(); ++i)
      if (moves.nodes[i] > 0)
        move_static(NodeMove{p, moves.to[i], moves.nodes[i]});
  }
  rep_.balance.iterations = plan.size();
  rep_.balance.by_work = true;
  rep_.balance.time_s = m_.now_s() - t_lb;
}

void OctreeFrame::balance_static_passes() {
  m_.set_phase(phase::load_balancing);
  const double t_lb = m_.now_s();
  std::vector<uint64_t> load(P_, 0);
  std::vector<std::vector<uint64_t>> weights(P_);
  for (uint32_t p = 0; p < P_; ++p) {
    if (opt_.balance_by_work) {
      for (const HeldNode& hn : pe_[p].held)
        weights[p].push_back(predicted_cycles(hn));
    } else {
      weights[p].assign(pe_[p].held.size(), 1);
    }
    load[p] = std::accumulate(weights[p].begin(), weights[p].end(), uint64_t{0});
  }
  if (opt_.balance_by_work)
    m_.compute_all(k_.memory_word * V_, {}, "lb_predict"); // each PE sums its nodes' predicted cycles
  // The total (the cap) by a reduction; the prefix sums of the excesses
  // over the cap and of the deficits under it, each a scan: the reduction
  // tree's up-sweep and down-sweep, two reductions' time. From them each
  // PE knows the prefix ranges it gives or takes, hence its moves.
  m_.acu_reduce(1, "lb_reduce");
  m_.acu_reduce(2, "lb_reduce");
  m_.acu_reduce(2, "lb_reduce");
  m_.compute_all(4 * k_.memory_word, {}, "lb_predict"); // each PE its range's ends
  const std::vector<BalanceMove> plan = plan_balance(load);
  std::vector<NodeMove> moves;
  if (opt_.balance_by_work) {
    for (uint32_t p = 0; p < P_; ++p) {
      const DonorMoves dm = donor_moves(plan, p, weights[p]);
      for (size_t i = 0; i < dm.to.size(); ++i)
        if (dm.nodes[i] > 0)
          moves.push_back(NodeMove{p, dm.to[i], dm.nodes[i]});
    }
  } else {
    for (const BalanceMove& bm : plan)
      moves.push_back(NodeMove{bm.from, bm.to, static_cast<uint32_t>(bm.amount)});
  }
  const std::vector<std::vector<uint32_t>> passes = router_passes(moves);
  move_in_passes(moves, passes);
  rep_.balance.iterations = 1;
  rep_.balance.passes = passes.size();
  rep_.balance.by_work = opt_.balance_by_work;
  rep_.balance.time_s = m_.now_s() - t_lb;
}

void OctreeFrame::move_in_passes(const std::vector<NodeMove>& moves, const std::vector<std::vector<uint32_t>>& passes) {
  std::vector<Packed> packs;
  std::vector<RouterRequest> reqs;
  std::vector<uint64_t> unpack(P_, 0);
  for (const std::vector<uint32_t>& pass : passes) {
    packs.resize(pass.size());
    reqs.clear();
    uint32_t wire = 0;
    for (size_t k = 0; k < pass.size(); ++k) {
      const NodeMove& mv = moves[pass[k]];
      take_nodes(pe_[mv.from].held, 0, mv.count, !opt_.fetch_surrounding, filter_, packs[k]);
      reqs.push_back({mv.from, mv.to});
      wire = std::max(wire, packs[k].wire_bytes);
    }
    // Records only for a transit hook to watch (Machine::observes_transit).
    wire_.assign(m_.observes_transit() ? reqs.size() * uint64_t{wire} : 0, std::byte{0});
    const OpCounters oc = m_.router_send_data(reqs, wire_, wire, wire, "lb_static");
    rep_.balance.collisions += oc.collisions;
    rep_.balance.transfers += reqs.size();
    for (size_t k = 0; k < pass.size(); ++k) {
      const uint32_t to = moves[pass[k]].to;
      rep_.balance.nodes_moved += packs[k].nodes.size();
      rep_.balance.bytes += packs[k].wire_bytes;
      unpack[to] = k_.classify * packs[k].wire_bytes;
      for (auto& n : packs[k].nodes)
        pe_[to].held.push_back(std::move(n));
    }
    m_.compute(unpack, "lb_unpack"); // the receivers classify the voxels that came, at once
    for (const RouterRequest& r : reqs)
      unpack[r.dst_pe] = 0;
  }
}

// One move by router send, each node with the voxels around it that
// sampling needs; the receiver classifies the voxels that came.
void OctreeFrame::move_static(const NodeMove& mv) {
  Packed& pk = packed_;
  take_nodes(pe_[mv.from].held, 0, mv.count, !opt_.fetch_surrounding, filter_, pk);
  wire_.assign(pk.wire_bytes, std::byte{0});
  const RouterRequest req{mv.from, mv.to};
  const OpCounters oc = m_.router_send_data({&req, 1}, wire_, pk.wire_bytes, pk.wire_bytes, "lb_static");
  rep_.balance.collisions += oc.collisions;
  rep_.balance.nodes_moved += pk.nodes.size();
  rep_.balance.bytes += pk.wire_bytes;
  ++rep_.balance.transfers;
  m_.compute_one(mv.to, k_.classify * pk.wire_bytes, "lb_unpack");
  for (auto& n : pk.nodes)
    pe_[mv.to].held.push_back(std::move(n));
}

// Every PE's nodes once the node steps are done. Without dynamic balancing
// they are the nodes it holds now; with it, the balancing is played on the
// node counts first (balance_plan.hpp): it depends on nothing else.
std::vector<Holding> OctreeFrame::final_holdings() const {
  std::vector<Holding> hold(P_);
  if (variant_.balancing != Balancing::dynamic) {
    for (uint32_t p = 0; p < P_; ++p)
      for (const HeldNode& hn : pe_[p].held)
        hold[p].add(hn, hn.carries_region, filter_);
    return hold;
  }
  std::vector<uint32_t> counts(P_);
  std::vector<const HeldNode*> by_id;
  for (uint32_t p = 0; p < P_; ++p) {
    counts[p] = static_cast<uint32_t>(pe_[p].held.size());
    for (const HeldNode& hn : pe_[p].held)
      by_id.push_back(&hn);
  }
  const DynamicOutcome out = play_dynamic_balance(counts, nb_, bal_.dynamic_n);
  for (uint32_t p = 0; p < P_; ++p)
    for (uint32_t id : out.nodes[p])
      hold[p].add(*by_id[id], (out.moved[id] && !opt_.fetch_surrounding) || by_id[id]->carries_region, filter_);
  return hold;
}

void OctreeFrame::check_memory_before_rotation() {
  for (const Holding& ho : final_holdings()) {
    expected_octree_bytes_ = std::max(expected_octree_bytes_, ho.octree_bytes);
    if (opt_.precomposite)
      expected_pending_bytes_ = std::max(expected_pending_bytes_, ho.voxels * pending_sample_bytes);
  }
  const MemoryUse mu = frame_memory(L_, h_, c_.byte_valued,
                                    expected_octree_bytes_ + expected_pending_bytes_ + shading_memory(opt_, L_, h_));
  r_.pe_memory_bytes = mu.total();
  check_memory(m_, mu,
               "variant " + variant_.name + (opt_.precomposite ? " with pre-compositing" : "") + filter_and_halo(opt_, h_));
}

void OctreeFrame::order_nodes() {
  if (!opt_.nodes_by_size)
    return;
  for (PeNodes& n : pe_)
    order_by_size(n.held);
}

void OctreeFrame::report_nodes() {
  rep_.nodes_per_pe_after.resize(P_);
  for (uint32_t p = 0; p < P_; ++p) {
    const auto& held = pe_[p].held;
    rep_.nodes_per_pe_after[p] = static_cast<uint32_t>(held.size());
    uint64_t bytes = uint64_t{octree_node_bytes} * held.size();
    for (const auto& hn : held) {
      rep_.largest_node_voxels = std::max(rep_.largest_node_voxels, hn.node.voxels());
      bytes += hn.carries_region ? region_bytes_raw(hn.node, filter_) : 0;
    }
    rep_.octree_bytes_max = std::max(rep_.octree_bytes_max, bytes);
  }
  rep_.max_per_pe_after = *std::max_element(rep_.nodes_per_pe_after.begin(), rep_.nodes_per_pe_after.end());
  if (rep_.octree_bytes_max != expected_octree_bytes_)
    throw std::logic_error("octree frame: octree bytes differ from the memory check's");
}

FrameResult OctreeFrame::finish(OctreeReport* rep_out) {
  report_nodes();
  if (opt_.exact_node_sampling)
    finish_exact_report();
  blk_ = PeBlocks(); // the compositing reads the samples alone
  asg_ = Assignment();
  m_.set_phase(phase::compositing);
  const double t_comp = m_.now_s();
  r_.image = opt_.precomposite ? composite_tree(m_, L_, pre_col_, opt_.early_termination)
                               : composite_frame(m_, L_, {ss_.data(), ss_.size()}, opt_.early_termination, ss_written_);
  r_.compositing_s = m_.now_s() - t_comp + r_.precomposite.merge_s;
  if (rep_out)
    *rep_out = std::move(rep_);
  return std::move(r_);
}

} // namespace octree_detail

using octree_detail::OctreeFrame;

FrameResult render_octree_variant(Machine& m, const FrameScene& scene, const OctreeVariant& variant,
                                  const BalanceOptions& bal, const OctreeStore* store, OctreeReport* rep_out) {
  const FrameOptions& opt = scene.options;
  OctreeFrame f(m, scene, variant, bal, store);
  f.preprocess();                                  // apart from the frame, as in the paper
  if (variant.balancing == Balancing::static_slack) { // apart from the frame, as in the paper
    if (bal.passes)
      f.balance_static_passes();
    else if (opt.balance_by_work)
      f.balance_static_by_work();
    else
      f.balance_static();
  }
  f.order_nodes();
  f.check_memory_before_rotation();
  f.rotate();
  return f.finish(rep_out);
}

} // namespace pwsim
