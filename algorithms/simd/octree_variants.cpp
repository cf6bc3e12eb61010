#include "octree_variants.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "balance_plan.hpp"
#include "mimd_balance_plan.hpp"
#include "geometry.hpp"
#include "kernel_costs.hpp"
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

Packed take_nodes(std::vector<HeldNode>& from, size_t keep_from, uint32_t count, bool carry, Filter f) {
  Packed p;
  while (count > 0 && from.size() > keep_from) {
    HeldNode h = std::move(from.back());
    from.pop_back();
    if (!h.carries_region && carry)
      carry_region(h, f); // the donor reads the voxels around it from its halo'd block
    p.wire_bytes += octree_node_bytes + (carry ? region_bytes_raw(h.node, f) : 0);
    p.nodes.push_back(std::move(h));
    --count;
  }
  return p;
}

// One PE's nodes in a frame: the list it holds and the one it runs next.
// Balancing takes nodes only from beyond `next`, so held[i] is final once
// node step i has run it.
struct PeNodes {
  std::vector<HeldNode> held;
  size_t next = 0;
  bool has_node() const { return next < held.size(); }
  uint32_t left() const { return static_cast<uint32_t>(held.size() - next); }
  const HeldNode& current() const { return held[next]; }
};

// What a PE holds once the frame's node steps are done, for the memory
// check: the octree (nodes and the voxels moved nodes carry) and the
// voxels of its nodes (one pending sample each when pre-compositing).
struct Holding {
  uint64_t octree_bytes = 0, voxels = 0;
  void add(const HeldNode& n, bool carries_region, Filter f) {
    octree_bytes += octree_node_bytes + (carries_region ? region_bytes_raw(n.node, f) : 0);
    voxels += n.node.voxels();
  }
};
constexpr uint64_t pending_sample_bytes = 12; // PendingSample: destination, slot, value

// One frame of an octree variant, one method per step of the SIMD program:
// render_octree_variant calls them in order.
class OctreeFrame {
public:
  OctreeFrame(Machine& m, const Layout& L, const Volume& vol, const Classified& c, const Vec3& view_deg,
              const FrameOptions& opt, const OctreeVariant& variant, double threshold, const BalanceOptions& bal,
              const OctreeStore* store);
  // Classification (and shading), the halo exchange, every PE's octree.
  void preprocess();
  // Static balancing: the plan of balance_plan.hpp, carried out.
  void balance_static();
  // Static balancing by predicted cost: the MIMD plan (core/mimd_balance_plan)
  // on predicted cycles, carried out by router sends.
  void balance_static_by_work();
  // The PE memory the frame will need, checked before the rotation.
  void check_memory_before_rotation();
  // The node steps (each after a dynamic-balancing step when the variant
  // balances dynamically), then the pre-composited sends.
  void rotate();
  // The report and the compositing phase.
  FrameResult finish(OctreeReport* rep_out);

private:
  void build_octrees();
  void move_static(const NodeMove& mv);
  uint64_t predicted_cycles(const HeldNode& hn) const;
  std::vector<Holding> final_holdings() const;
  void dynamic_step();
  void carry_gives(int dir, const std::vector<NodeGive>& gives);
  void node_step();
  // Per active PE, the values of its node's voxels' destination points: one
  // value for the whole node (centre sampling) or one per voxel (exact).
  using NodeValues = std::vector<std::vector<Voxel2>>;
  NodeValues sample_nodes(uint32_t* max_k);
  NodeValues sample_exact(uint32_t max_k);
  void sample_exact_point(uint32_t v, NodeValues& value);
  void queue_pending(const NodeValues& value);
  void send_samples(const NodeValues& value, uint32_t max_k);
  void finish_exact_report();

public:
  // node_order = "size": every PE's nodes by decreasing size, before the rotation.
  void order_nodes();

private:
  void report_nodes();

  Machine& m_;
  const Topology& topo_;
  const Layout& L_;
  const Volume& vol_;
  const Classified& c_;
  const Vec3 view_deg_;
  const FrameOptions& opt_;
  const OctreeVariant& variant_;
  const double threshold_;
  const BalanceOptions bal_;
  const OctreeStore* store_; // the run's octrees, built before its frames (nullptr: none)
  const KernelCosts k_;
  const uint32_t P_, V_;
  const int64_t h_;
  const Filter filter_;
  TapGather gather_; // gather_corners' buffers, reused every step
  const NeighbourFn nb_;

  FrameResult r_;
  OctreeReport rep_;
  PeBlocks blk_;
  std::vector<PeNodes> pe_;
  uint64_t expected_octree_bytes_ = 0, expected_pending_bytes_ = 0; // from the memory check

  // The rotation's state.
  Assignment asg_;
  Mat3 R_{};
  Vec3 ctr_{};
  uint64_t cyc_step_ = 0, send_cycles_ = 0;
  std::vector<uint8_t> active_;                      // PEs that run a node this step
  std::vector<std::vector<SampleRecord>> ss_;        // per PE: its screen-space samples by slot
  std::vector<std::vector<PendingSample>> pending_;  // pre-compositing: per PE, its samples
  std::vector<std::vector<ColumnCA>> pre_col_;       // pre-compositing: per PE, the merged columns
  double dyn_time_ = 0;
  std::vector<uint64_t> not_within_; // exact sampling: per PE, points not within their node
  bool corners_local(uint32_t p, const SamplePoint& sp) const;
  // Whether a moved node's carried voxels hold what the sample reads (else
  // it reads the PE's halo'd block and fetches the rest, as an own node).
  bool carried_holds(const HeldNode& hn, const SamplePoint& sp) const {
    return hn.carries_region && region_holds(hn, sp, filter_, L_.vol);
  }
  uint64_t fetch_ops() const;
};

OctreeFrame::OctreeFrame(Machine& m, const Layout& L, const Volume& vol, const Classified& c, const Vec3& view_deg,
                         const FrameOptions& opt, const OctreeVariant& variant, double threshold,
                         const BalanceOptions& bal, const OctreeStore* store)
    : m_(m), topo_(m.topology()), L_(L), vol_(vol), c_(c), view_deg_(view_deg), opt_(opt), variant_(variant),
      threshold_(threshold), bal_(bal), store_(store), k_(KernelCosts::from(m.spec())), P_(topo_.pe_count()),
      V_(L.voxels_per_pe()), h_(frame_halo(opt, L)),
      filter_(opt.filter),
      nb_([this](uint32_t p, int d) { return topo_.neighbour(p, all_dirs[static_cast<size_t>(d)]); }),
      pe_(P_), active_(P_), not_within_(P_, 0) {
  r_.halo_used = static_cast<uint32_t>(h_);
  r_.schedule = opt.nodes_by_size ? "node order, largest first" : "node order";
  // The view's assignment (host work: no simulated time); exact sampling
  // needs it before the octrees are built.
  asg_ = make_assignment(L_.vol, view_deg_);
  r_.paired_voxels = asg_.paired;
  R_ = rotation_matrix(view_deg_);
  ctr_ = volume_centre(L_.vol);
  rep_.exact = opt.exact_node_sampling;
  cyc_step_ = k_.vp_loop_iteration + k_.transform + k_.octree_node_visit;
  // A send step of the SIMD router: every cluster's channel serves its PEs
  // in turn, each pass a circuit set-up and the record at the channel's
  // bandwidth (both from the platform file).
  const double record_cycles = m.clock_hz() * sample_wire_bytes / m.channel_out(0).bandwidth_Bps;
  send_cycles_ = uint64_t{topo_.pes_per_cluster()} *
                 static_cast<uint64_t>(std::llround(m.spec().real("router_setup_cycles") + record_cycles));
}

void OctreeFrame::preprocess() {
  m_.set_phase(phase::preprocessing);
  const double t_pre = m_.now_s();
  blk_ = classify_and_exchange(m_, L_, c_, k_, opt_, h_);
  build_octrees();
  // Building visits every voxel once (the sort and merge of the paper).
  m_.compute_all(k_.octree_node_visit * V_, {}, "octree_build");
  rep_.nodes_per_pe_before.resize(P_);
  for (uint32_t p = 0; p < P_; ++p)
    rep_.nodes_per_pe_before[p] = static_cast<uint32_t>(pe_[p].held.size());
  rep_.max_per_pe_before = *std::max_element(rep_.nodes_per_pe_before.begin(), rep_.nodes_per_pe_before.end());
  r_.preprocessing_s = m_.now_s() - t_pre;
}

// Each PE's octree: from the run's store when it holds this setting's
// (OctreeStore), built here otherwise.
void OctreeFrame::build_octrees() {
  // Exact sampling keeps every voxel whose destination's reconstruction
  // reads a voxel of non-zero opacity (each PE: one transform and a read per filter tap, a voxel).
  const bool keep = opt_.exact_node_sampling && variant_.remove_empty;
  if (keep)
    m_.compute_all((k_.transform + uint64_t(tap_count(filter_)) * k_.memory_word) * V_, {}, "exact_keep_flags");
  const auto* stored = store_ ? store_->find(vol_, L_, variant_, threshold_) : nullptr;
  std::vector<uint8_t> flags;
  for (uint32_t p = 0; p < P_; ++p) {
    if (keep) {
      const std::vector<uint8_t> values = quantise_block(vol_, L_, p);
      OctreeOptions oo = octree_options(variant_, threshold_);
      rep_.exact_sampling.nodes_threshold_rule +=
          stored ? (*stored)[p].size() : build_octree(values, L_.sub, oo).size();
      flags = exact_keep_flags(L_, c_, R_, ctr_, asg_.ss_of_voxel, p, filter_);
      oo.keep = &flags;
      pe_[p].held = held_nodes(build_octree(values, L_.sub, oo), L_, p);
    } else {
      pe_[p].held = held_nodes(stored ? (*stored)[p] : pe_octree(vol_, L_, p, variant_, threshold_), L_, p);
    }
    rep_.nodes_total += pe_[p].held.size();
  }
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

// One move by router send, each node with the voxels around it that
// sampling needs; the receiver classifies the voxels that came.
void OctreeFrame::move_static(const NodeMove& mv) {
  Packed pk = take_nodes(pe_[mv.from].held, 0, mv.count, !opt_.fetch_surrounding, filter_);
  std::vector<std::byte> wire(pk.wire_bytes);
  const RouterRequest req{mv.from, mv.to};
  const OpCounters oc = m_.router_send_data({&req, 1}, wire, pk.wire_bytes, pk.wire_bytes, "lb_static");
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

void OctreeFrame::rotate() {
  m_.set_phase(phase::rotation);
  const double t_rot = m_.now_s();
  build_shading_table(m_, k_, opt_);
  ss_.assign(P_, std::vector<SampleRecord>(V_, SampleRecord{0, 0, 0}));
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
    Packed pk = take_nodes(donor.held, donor.next + 1, g.count, !opt_.fetch_surrounding, filter_);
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
  NodeValues value = sample_nodes(&max_k);
  if (opt_.exact_node_sampling)
    value = sample_exact(max_k);
  if (opt_.precomposite)
    queue_pending(value); // no per-step sends
  else
    send_samples(value, max_k);
  for (uint32_t p = 0; p < P_; ++p)
    if (active_[p])
      ++pe_[p].next;
}

// The samples of the active PEs' nodes; *max_k = the largest node's voxels.
OctreeFrame::NodeValues OctreeFrame::sample_nodes(uint32_t* max_k) {
  std::vector<SamplePoint> sp(P_);
  // Own nodes sample from the halo'd block (fetching beyond it); moved
  // nodes from the voxels they brought where those suffice, else as own
  // nodes do.
  std::vector<SamplePoint> own(P_);
  for (uint32_t p = 0; p < P_; ++p) {
    active_[p] = pe_[p].has_node();
    if (!active_[p])
      continue;
    const HeldNode& hn = pe_[p].current();
    sp[p] = node_sample_point(L_, R_, ctr_, asg_.ss_of_voxel, hn, filter_);
    *max_k = std::max(*max_k, hn.node.voxels());
    if (!carried_holds(hn, sp[p]))
      own[p] = sp[p];
  }
  m_.compute_all(cyc_step_, active_, "node_visit");
  NodeValues value(P_);
  if (opt_.exact_node_sampling)
    return value; // sample_exact samples every destination point
  const TapBlock& taps = gather_corners(m_, L_, blk_, own, filter_, &r_.remote_fetches, gather_);
  m_.compute_all(sample_cycles(k_, opt_), active_, "resample");
  for (uint32_t p = 0; p < P_; ++p) {
    if (!active_[p])
      continue;
    const HeldNode& hn = pe_[p].current();
    value[p] = {carried_holds(hn, sp[p]) ? sample_region(c_, hn, sp[p], filter_) : interpolate(sp[p], taps.of(p), filter_)};
  }
  return value;
}

void OctreeFrame::queue_pending(const NodeValues& value) {
  for (uint32_t p = 0; p < P_; ++p) {
    if (!active_[p])
      continue;
    const HeldNode& hn = pe_[p].current();
    for (uint32_t v = 0; v < hn.node.voxels(); ++v) {
      const auto q = node_voxel(hn, v);
      const ScreenTarget t = screen_target(L_, asg_.ss_of_voxel, q[0], q[1], q[2]);
      pending_[p].push_back({t.pe, t.slot, value[p].size() == 1 ? value[p][0] : value[p][v]});
    }
  }
}

// The sends: voxel v of every active PE's node, for v < the largest node.
void OctreeFrame::send_samples(const NodeValues& value, uint32_t max_k) {
  for (uint32_t v = 0; v < max_k; ++v) {
    std::vector<RouterRequest> req;
    std::vector<SampleRecord> rec;
    for (uint32_t p = 0; p < P_; ++p) {
      if (!active_[p])
        continue;
      const HeldNode& hn = pe_[p].current();
      if (v >= hn.node.voxels())
        continue;
      const auto q = node_voxel(hn, v);
      const ScreenTarget t = screen_target(L_, asg_.ss_of_voxel, q[0], q[1], q[2]);
      req.push_back({p, t.pe});
      const Voxel2& x = value[p].size() == 1 ? value[p][0] : value[p][v];
      rec.push_back({x.i, x.a, t.slot});
    }
    const OpCounters sc =
        m_.router_send_data(req, bytes_of(rec), sizeof(SampleRecord), sample_wire_bytes, "sample_send");
    r_.sample_sends.messages += sc.messages;
    r_.sample_sends.bytes += sc.bytes;
    r_.sample_sends.passes += sc.passes;
    r_.ideal_send_passes += conflict_free_passes(m_.clusters(), req);
    for (size_t k = 0; k < req.size(); ++k)
      ss_[req[k].dst_pe][rec[k].slot] = rec[k];
  }
}

// Exact sampling: voxel step v of every active PE's node computes the
// reconstruction point of its v-th voxel's destination; a point whose
// voxels all lie in the node takes the node's value, any other is
// interpolated from the surrounding voxels (the halo'd block or the voxels
// a moved node carries, else fetched from the PEs holding them).
OctreeFrame::NodeValues OctreeFrame::sample_exact(uint32_t max_k) {
  NodeValues value(P_);
  for (uint32_t p = 0; p < P_; ++p)
    if (active_[p])
      value[p].assign(pe_[p].current().node.voxels(), Voxel2{0, 0});
  for (uint32_t v = 0; v < max_k; ++v)
    sample_exact_point(v, value);
  return value;
}

void OctreeFrame::sample_exact_point(uint32_t v, NodeValues& value) {
  std::vector<uint8_t> on(P_, 0), interp(P_, 0), homog(P_, 0);
  std::vector<SamplePoint> sp(P_), need(P_);
  ExactSamplingReport& ex = rep_.exact_sampling;
  for (uint32_t p = 0; p < P_; ++p) {
    if (!active_[p] || v >= value[p].size())
      continue;
    const HeldNode& hn = pe_[p].current();
    on[p] = 1;
    sp[p] = node_voxel_sample_point(L_, R_, ctr_, asg_.ss_of_voxel, hn, v, filter_);
    if (!sp[p].inside || reads_only_node(sp[p], hn, filter_)) {
      homog[p] = sp[p].inside;
      value[p][v] = sp[p].inside ? node_value(c_, hn) : Voxel2{0, 0};
      ex.points_without_interpolation += homog[p];
      continue;
    }
    interp[p] = 1;
    ++ex.points_interpolated;
    ++not_within_[p];
    if (hn.carries_region && region_holds(hn, sp[p], filter_, L_.vol))
      value[p][v] = sample_region(c_, hn, sp[p], filter_);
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
      value[p][v] = interpolate(need[p], taps.of(p), filter_);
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
  m_.set_phase(phase::compositing);
  const double t_comp = m_.now_s();
  r_.image = opt_.precomposite ? composite_tree(m_, L_, pre_col_, opt_.early_termination)
                               : composite_frame(m_, L_, ss_, opt_.early_termination);
  r_.compositing_s = m_.now_s() - t_comp + r_.precomposite.merge_s;
  if (rep_out)
    *rep_out = std::move(rep_);
  return std::move(r_);
}

} // namespace

FrameResult render_octree_variant(Machine& m, const Layout& L, const Volume& vol, const Classified& c,
                                  const Vec3& view_deg, const FrameOptions& opt, const OctreeVariant& variant,
                                  double threshold, const BalanceOptions& bal, const OctreeStore* store,
                                  OctreeReport* rep_out) {
  OctreeFrame f(m, L, vol, c, view_deg, opt, variant, threshold, bal, store);
  f.preprocess();                                  // apart from the frame, as in the paper
  if (variant.balancing == Balancing::static_slack) { // apart from the frame, as in the paper
    if (opt.balance_by_work)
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
