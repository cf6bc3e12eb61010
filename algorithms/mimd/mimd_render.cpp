#include "mimd_frame.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <numeric>
#include <string>
#include <utility>

#include <fstream>

#include <simgrid/s4u/Engine.hpp>

#include "compositing.hpp"
#include "errors.hpp"
#include "geometry.hpp"
#include "kernel_costs.hpp"
#include "memory.hpp"
#include "mimd_balance_plan.hpp"
#include "patterns.hpp"
#include "sampling.hpp"
#include "work_stealing.hpp"

namespace pwsim {

Layout make_mimd_layout(const PlatformSpec& spec, const Dims& vol) {
  const auto per_node = static_cast<uint32_t>(spec.params().pes_per_node);
  Layout l;
  l.vol = vol;
  if (spec.torus()) {
    const auto& t = spec.torus_dims();
    l.blocks = {per_node * t[0], t[1], t[2]};
  } else {
    // No geometry to follow: the most cubic grid of a power-of-two PE count
    // (Bz = 2^floor(k/3), then By, then Bx the larger), as the SIMD layout.
    const auto P = static_cast<uint32_t>(spec.params().pe_count);
    if (!std::has_single_bit(P))
      throw InputError(spec.file() + ": a fat-tree or dragonfly platform needs a power-of-two pe_count for its block grid");
    const auto k = static_cast<uint32_t>(std::countr_zero(P));
    const uint32_t kz = k / 3, ky = (k - kz) / 2, kx = k - kz - ky;
    l.blocks = {1u << kx, 1u << ky, 1u << kz};
  }
  l.tiles_x = 1;
  l.tiles_y = l.blocks[2];
  l.grid.cols = l.blocks[0];
  l.grid.rows = l.blocks[1] * l.blocks[2];
  for (int i = 0; i < 3; ++i) {
    if (vol[i] % l.blocks[i] != 0)
      throw InputError("volume dims " + std::to_string(vol[0]) + "x" + std::to_string(vol[1]) + "x" +
                       std::to_string(vol[2]) + " are not divisible by the MIMD block grid " +
                       std::to_string(l.blocks[0]) + "x" + std::to_string(l.blocks[1]) + "x" +
                       std::to_string(l.blocks[2]) + " of " + spec.file());
    l.sub[i] = vol[i] / l.blocks[i];
  }
  return l;
}

namespace mimd_detail {


void Frame::program(uint32_t p) {
  machine.set_phase(p, phase::preprocessing);
  preprocess(p);
  machine.barrier(p);
  if (p == 0)
    t_preprocessed = machine.now_s();
  if (balancing(Balancing::static_slack)) {
    machine.set_phase(p, phase::load_balancing);
    if (p == 0)
      t_balance_start = machine.now_s();
    balance_static(p);
    machine.barrier(p);
  }
  if (options.nodes_by_size && octree())
    order_by_size(pe[p].work); // its own list, before anyone steals from it
  machine.set_phase(p, phase::rotation); // every PE leaves the barrier at once
  if (p == 0)
    t_rotation_start = machine.now_s();
  // The rotation's work runs go to SimGrid in one piece each (the fast
  // fidelity): which of two PEs sending at one instant goes first changes
  // no count here, as its samples have a slot each; not with thieves, who
  // take from a PE's list without a message.
  machine.defer_compute(p, !balancing(Balancing::dynamic));
  rotate(p);
  machine.defer_compute(p, false);
  machine.barrier(p); // every PE has waited for its puts: all samples are delivered
  machine.set_phase(p, phase::compositing);
  if (p == 0)
    t_rotation_end = machine.now_s();
  composite(p);
}

void Frame::preprocess(uint32_t p) {
  machine.compute(p, cost.classify * voxels_per_pe, "classify");
  if (options.table_shading)
    machine.compute(p, cost.quantise_normal * voxels_per_pe, "quantise_normal");
  else if (options.shading)
    machine.compute(p, cost.shade * voxels_per_pe * std::max<uint32_t>(1, options.lights), "shade");
  exchange_halo(p);
  build_work_list(p);
  pe[p].tail = static_cast<uint32_t>(pe[p].work.size());
  if (!precompositing()) // pre-compositing receives segments, not a record a slot
    pe[p].samples.assign(voxels_per_pe, SampleRecord{0, 0, 0});
}

void Frame::build_work_list(uint32_t p) {
  auto& work = pe[p].work;
  if (!octree()) {
    work.reserve(voxels_per_pe);
    for (uint32_t s = 0; s < voxels_per_pe; ++s) {
      const auto q = layout.point_of(p, s);
      OctreeNode n;
      n.size = 1;
      work.push_back({n, {int32_t(q[0]), int32_t(q[1]), int32_t(q[2])}, {}});
    }
    return;
  }
  const std::vector<uint8_t> values = quantise_block(volume, layout, p);
  std::vector<uint8_t> flags;
  const OctreeOptions oo = octree_options(p, values, flags);
  for (HeldNode& n : held_nodes(build_octree(values, layout.sub, oo), layout, p))
    work.push_back(std::move(n));
  machine.compute(p, cost.octree_node_visit * voxels_per_pe, "octree_build");
  pe[p].nodes_before = static_cast<uint32_t>(work.size());
}

OctreeOptions Frame::octree_options(uint32_t p, const std::vector<uint8_t>& values, std::vector<uint8_t>& flags) {
  OctreeOptions oo;
  oo.condensation = variant->condensation;
  oo.remove_empty = variant->remove_empty;
  oo.threshold = threshold;
  if (!options.exact_node_sampling || !variant->remove_empty)
    return oo;
  // Exact sampling keeps every voxel whose destination's reconstruction
  // reads a voxel of non-zero opacity: a transform and 8 reads a voxel.
  report.nodes.exact_sampling.nodes_threshold_rule += build_octree(values, layout.sub, oo).size();
  flags = exact_keep_flags(layout, classified, rotation, centre, assignment.ss_of_voxel, p, filter);
  machine.compute(p, (cost.transform + uint64_t(tap_count(filter)) * cost.memory_word) * voxels_per_pe, "exact_keep_flags");
  oo.keep = &flags;
  return oo;
}

void Frame::exchange_halo(uint32_t p) {
  const LocalBlock& lb = blocks[p];
  for (int axis = 0; axis < 3; ++axis) {
    PendingSends sends;
    uint32_t expected = 0;
    const uint32_t box = box_halo_x + static_cast<uint32_t>(axis);
    for (int sign : {+1, -1}) {
      auto b = layout.block_of_pe(p);
      const int64_t nb = int64_t(b[axis]) + sign;
      if (nb < 0 || nb >= layout.blocks[axis])
        continue; // the volume's face: the halo stays 0
      ++expected;
      b[axis] = static_cast<uint32_t>(nb);
      const uint32_t dst = layout.pe_of_block(b[0], b[1], b[2]);
      const HaloBox hb = halo_send_box(lb, layout, axis, sign);
      auto pk = std::make_unique<Packet>();
      append_pod(pk->data, hb); // the box; its voxels are the store's (Frame::blocks)
      machine.compute(p, cost.memory_word * 2 * hb.count(), "halo_pack");
      // With table shading each voxel's 16-bit normal index travels beside its values.
      const uint64_t bytes = hb.count() * (sizeof(Voxel2) + (options.table_shading ? 2 : 0));
      report.halo_messages += 1;
      report.halo_bytes += bytes;
      machine.put(p, dst, box, std::move(pk), bytes, std::string("halo_") + "xyz"[axis], sends);
    }
    for (uint32_t k = 0; k < expected; ++k) {
      auto pk = machine.get(p, box);
      size_t off = 0;
      const auto hb = read_pod<HaloBox>(pk->data, off);
      machine.compute(p, cost.memory_word * 2 * hb.count(), "halo_unpack");
    }
    machine.wait_sends(p, sends);
  }
}

void Frame::balance_static(uint32_t p) {
  // What is balanced: node counts (the paper's criterion, 32-bit words), or
  // the work the rotation will charge for the nodes (64-bit words).
  auto& work = pe[p].work;
  std::vector<uint64_t> weights(work.size(), 1);
  if (mimd.balance_by_work)
    std::transform(work.begin(), work.end(), weights.begin(), [&](const HeldNode& hn) { return item_cycles(hn); });
  const uint64_t own = std::accumulate(weights.begin(), weights.end(), uint64_t{0});
  if (mimd.balance_by_work)
    machine.compute(p, cost.vp_loop_iteration * work.size(), "lb_weigh");
  gather_loads(p, own, mimd.balance_by_work ? 8 : 4);
  // Every PE computes the same plan (core/mimd_balance_plan.hpp): charged
  // to each, made once on the host.
  machine.compute(p, cost.vp_loop_iteration * pes, "lb_plan");
  const SharedBalance& b = balance_plan();
  // p's moves as donor: the plan lists the donors in increasing PE order.
  const auto [lo, hi] = std::equal_range(b.plan.begin(), b.plan.end(), BalanceMove{p, 0, 0},
                                         [](const BalanceMove& x, const BalanceMove& y) { return x.from < y.from; });
  PendingSends sends;
  send_nodes(p, std::vector<BalanceMove>(lo, hi), weights, sends);
  receive_nodes(p, b.transfers_to[p]);
  machine.wait_sends(p, sends);
  pe[p].tail = static_cast<uint32_t>(work.size());
}

const std::vector<uint64_t>& Frame::gather_loads(uint32_t p, uint64_t own, uint32_t word) {
  // Recursive doubling: in round r, PE p and PE p ^ 2^r swap the 2^r loads
  // each holds (those of its aligned block of 2^r PEs). The messages carry
  // their bytes on the wire only: every PE's load is in balance.load, which
  // each PE fills in before it sends (SharedBalance).
  if (balance.load.size() != pes)
    balance.load.assign(pes, 0);
  balance.load[p] = own;
  for (uint32_t r = 0; (1u << r) < pes; ++r) {
    const uint32_t partner = p ^ (1u << r);
    auto pk = std::make_unique<Packet>();
    pk->tag = r;
    const uint64_t bytes = uint64_t{word} << r;
    PendingSends sends;
    report.balance_messages += 1;
    report.balance_bytes += bytes;
    machine.put(p, partner, box_balance, std::move(pk), bytes, "lb_allgather", sends);
    get_matching(p, box_balance, [&](const Packet& x) { return x.tag == r && x.src == partner; });
    machine.wait_sends(p, sends);
  }
  return balance.load;
}

const SharedBalance& Frame::balance_plan() {
  if (!balance.planned) {
    balance.plan = plan_balance(balance.load);
    balance.transfers_to.assign(pes, 0);
    for (const BalanceMove& mv : balance.plan)
      ++balance.transfers_to[mv.to];
    balance.planned = true;
  }
  return balance;
}

void Frame::send_nodes(uint32_t p, const std::vector<BalanceMove>& plan, const std::vector<uint64_t>& weights,
                       PendingSends& sends) {
  const DonorMoves moves = donor_moves(plan, p, weights);
  const std::vector<uint32_t>& to = moves.to;
  const std::vector<uint32_t>& nodes = moves.nodes;
  auto& work = pe[p].work;
  for (size_t i = 0; i < to.size(); ++i) {
    auto pk = std::make_unique<Packet>();
    pk->tag = transfer_tag;
    uint64_t wire = 0;
    for (uint32_t k = 0; k < nodes[i]; ++k) {
      HeldNode hn = std::move(work.back());
      work.pop_back();
      append_pod(pk->data, MovedNode{hn.node, hn.origin});
      wire += moved_node_bytes(hn);
    }
    wire = std::max<uint64_t>(wire, 1);
    report.nodes_moved += nodes[i];
    report.balance_messages += 1;
    report.balance_bytes += wire;
    machine.put(p, to[i], box_balance, std::move(pk), wire, "lb_static", sends);
  }
}

void Frame::receive_nodes(uint32_t p, uint32_t transfers) {
  for (uint32_t k = 0; k < transfers; ++k) {
    auto in = get_matching(p, box_balance, [](const Packet& x) { return x.tag == transfer_tag; });
    size_t off = 0;
    uint64_t nodes = 0;
    while (off < in->data.size()) {
      const auto mn = read_pod<MovedNode>(in->data, off);
      HeldNode hn{mn.node, mn.origin, {}};
      carry_region(hn); // the voxels that came with it (the sender's halo'd block)
      ++nodes;
      pe[p].work.push_back(std::move(hn));
    }
    machine.compute(p, classify_moved_cycles() * nodes, "lb_unpack");
  }
}

void Frame::composite(uint32_t p) {
  if (precompositing()) {
    merge_received(p);
  } else {
    receive_samples(p);
    uint64_t done = 0;
    pe[p].columns = composite_columns(layout, pe[p].samples, options.early_termination, &done);
    machine.compute(p, cost.composite * (options.early_termination < 1.0 ? done : uint64_t{voxels_per_pe}),
                    "composite_local");
  }
  composite_tree(p);
}

void Frame::composite_tree(uint32_t p) {
  auto& columns = pe[p].columns;
  // The binary tree over the z-blocks: at span s, a block at an odd multiple
  // of s sends its columns to the block s in front and is done.
  const uint32_t cols = layout.sub[0] * layout.sub[1];
  const auto b = layout.block_of_pe(p);
  for (uint32_t span = 1; span < layout.blocks[2]; span *= 2) {
    if (b[2] % (2 * span) == span) {
      const uint32_t front = layout.pe_of_block(b[0], b[1], b[2] - span);
      auto pk = std::make_unique<Packet>();
      pk->tag = span;
      pk->data.resize(cols * sizeof(ColumnCA));
      std::memcpy(pk->data.data(), columns.data(), pk->data.size());
      PendingSends sends;
      machine.put(p, front, box_tree, std::move(pk), cols * sizeof(ColumnCA), "composite_tree", sends);
      machine.wait_sends(p, sends);
      return; // its columns are in front now
    }
    if (b[2] % (2 * span) == 0 && b[2] + span < layout.blocks[2]) {
      const uint32_t back = layout.pe_of_block(b[0], b[1], b[2] + span);
      auto pk = get_matching(p, box_tree, [&](const Packet& x) { return x.src == back && x.tag == span; });
      std::vector<ColumnCA> back_columns(cols);
      std::memcpy(back_columns.data(), pk->data.data(), pk->data.size());
      combine_columns(columns, back_columns, options.early_termination);
      machine.compute(p, cost.composite * cols, "composite_tree");
    }
  }
}

// The frame's result and the MIMD report, after the run (`t0`: its start).
FrameResult Frame::result(double t0) {
  double t_end = t0;
  for (const auto& s : machine.pe_stats())
    t_end = std::max(t_end, s.finish_s);
  FrameResult r;
  r.halo_used = static_cast<uint32_t>(halo);
  r.schedule = balancing(Balancing::dynamic) ? "work list + stealing" : "work list";
  r.preprocessing_s = t_preprocessed - t0;
  r.rotation_s = t_rotation_end - t_rotation_start;
  r.compositing_s = t_end - t_rotation_end;
  std::vector<std::vector<ColumnCA>> columns(pes);
  for (uint32_t p = 0; p < pes; ++p)
    columns[p] = std::move(pe[p].columns);
  r.image = image_from_roots(layout, columns);
  r.sample_sends.messages = report.sample_messages;
  r.sample_sends.bytes = report.sample_bytes;
  r.remote_fetches = report.remote_fetches;
  r.pe_memory_bytes = frame_memory(layout, halo, classified.byte_valued, mimd_pending_bytes(options, layout, halo)).total();
  if (precompositing()) {
    r.precomposited = true;
    r.precomposite = std::move(precomposite);
    summarise_pieces(layout, r.precomposite);
    // The slowest PE's: the PEs composite at once, each its own samples.
    for (uint32_t p = 0; p < pes; ++p) {
      r.precomposite.local_compositing_s = std::max(r.precomposite.local_compositing_s, pe[p].precomposite_s);
      r.precomposite.merge_s = std::max(r.precomposite.merge_s, pe[p].merge_s);
    }
    r.precomposite_geometric_zeros = precomposite_zeros;
  }

  MimdReport& rep = report;
  rep.octree = octree();
  rep.nodes.exact = options.exact_node_sampling && octree();
  if (rep.nodes.exact) {
    ExactSamplingReport& ex = rep.nodes.exact_sampling;
    for (uint32_t p = 0; p < pes; ++p)
      ex.epsilon = std::max(ex.epsilon, pe[p].not_within);
    ex.c_s = ex.fetch_operations ? ex.fetch_s / double(ex.fetch_operations) : 0.0;
    ex.estimate_4_epsilon_c_s = 4.0 * double(ex.epsilon) * ex.c_s;
  }
  rep.seed = mimd.seed;
  rep.static_balance_s = balancing(Balancing::static_slack) ? t_rotation_start - t_balance_start : 0.0;
  std::vector<uint32_t> nodes_before(pes);
  rep.rotation_busy_s.resize(pes);
  rep.rotation_done_s.resize(pes);
  rep.items_done.resize(pes);
  for (uint32_t p = 0; p < pes; ++p) {
    rep.rotation_busy_s[p] = pe[p].busy_s;
    rep.rotation_done_s[p] = pe[p].done_at_s - t_rotation_start;
    rep.items_done[p] = pe[p].items_done;
    rep.items_total += pe[p].items_done;
    nodes_before[p] = pe[p].nodes_before;
  }
  const auto& busy = rep.rotation_busy_s;
  rep.busy_max_s = *std::max_element(busy.begin(), busy.end());
  rep.busy_mean_s = std::accumulate(busy.begin(), busy.end(), 0.0) / pes;
  rep.done_min_s = *std::min_element(rep.rotation_done_s.begin(), rep.rotation_done_s.end());
  rep.done_max_s = *std::max_element(rep.rotation_done_s.begin(), rep.rotation_done_s.end());
  if (octree()) {
    auto& n = rep.nodes;
    n.nodes_per_pe_before = nodes_before;
    n.nodes_per_pe_after = rep.items_done;
    n.nodes_total = std::accumulate(nodes_before.begin(), nodes_before.end(), uint64_t{0});
    n.max_per_pe_before = *std::max_element(nodes_before.begin(), nodes_before.end());
    n.max_per_pe_after = *std::max_element(rep.items_done.begin(), rep.items_done.end());
  }
  return r;
}

// What the MIMD frame refuses before it starts (InputError).
void check_request(const MimdMachine& m, const Layout& layout, const FrameOptions& opt,
                   const std::optional<OctreeVariant>& variant, const MimdOptions& mo) {
  if (opt.precomposite && !segment_addressable(layout))
    throw InputError("pre-compositing on this MIMD platform: a PE's screen block of " + std::to_string(layout.sub[0]) +
                     "x" + std::to_string(layout.sub[1]) + "x" + std::to_string(layout.sub[2]) +
                     " is beyond a segment's address (at most 65536 columns and 256 z; use more PEs)");
  if (variant && variant->balancing == Balancing::static_slack && !std::has_single_bit(m.pe_count()))
    throw InputError("static balancing on a MIMD platform needs a power-of-two PE count (recursive doubling)");
  if (mo.flush_records == 0 || mo.steal_chunk == 0)
    throw InputError("MIMD options: flush_records and steal_chunk must be at least 1");
}

// The frame's memory on a PE against the platform's (InputError if it does not fit).
void check_memory(const MimdMachine& m, const Layout& layout, const Classified& classified, int64_t halo,
                  const FrameOptions& opt) {
  const MemoryUse mu = frame_memory(layout, halo, classified.byte_valued, mimd_pending_bytes(opt, layout, halo));
  check_mimd_memory(static_cast<uint64_t>(m.spec().params().pe_memory_bytes), m.spec().source_of("pe_memory_bytes"),
                    mu, filter_and_halo(opt, halo));
}

} // namespace mimd_detail

using namespace mimd_detail;

namespace {

// SimGrid puts a guard page below each actor's stack (contexts/guard-size),
// which makes two memory mappings an actor: past the kernel's limit
// (/proc/sys/vm/max_map_count, 65530 by default), at about 32,000 PEs,
// SimGrid stops ("Failed to protect stack"). Frames with that many actors
// run without the guard pages; the simulated results do not depend on them.
void drop_stack_guards_beyond_map_limit(uint32_t actors) {
  uint64_t limit = 65530;
  std::ifstream("/proc/sys/vm/max_map_count") >> limit;
  if (2 * uint64_t{actors} + 4096 > limit)
    simgrid::s4u::Engine::set_config("contexts/guard-size:0");
}

} // namespace

uint64_t mimd_pending_bytes(const FrameOptions& opt, const Layout& layout, int64_t halo) {
  const uint64_t v = layout.voxels_per_pe();
  return v * sizeof(SampleRecord) + (opt.precomposite ? v * sizeof(PendingSample) : 0) +
         shading_memory(opt, layout, halo);
}

FrameResult render_mimd(Simulation& sim, const FrameScene& scene, const std::optional<OctreeVariant>& variant,
                        const MimdOptions& mimd_options, MimdReport* report) {
  MimdMachine& m = sim.mimd_machine();
  check_request(m, scene.layout, scene.options, variant, mimd_options);
  Frame f(m, scene, variant, mimd_options);
  check_memory(m, scene.layout, scene.classified, f.halo, scene.options);
  m.set_mailboxes(box_names());
  m.clear_stats();
  const double t0 = m.now_s();
  drop_stack_guards_beyond_map_limit(m.pe_count());
  sim.run_mimd([&f](MimdMachine&, uint32_t pe) { f.program(pe); });
  FrameResult r = f.result(t0);
  if (report)
    *report = std::move(f.report);
  return r;
}

} // namespace pwsim
