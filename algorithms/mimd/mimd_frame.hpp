// The MIMD frame, one program per PE (internal to algorithms/mimd): the
// PEs' state and the Frame that mimd_render.cpp (set-up, halo, static
// balancing, compositing, the result) and mimd_rotation.cpp (the work
// loop, work stealing, sampling, the samples' sends) implement together.
#pragma once

#include "mimd_render.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <numeric>
#include <string>
#include <unordered_map>
#include <utility>

#include "compositing.hpp"
#include "errors.hpp"
#include "geometry.hpp"
#include "kernel_costs.hpp"
#include "memory.hpp"
#include "mimd_balance_plan.hpp"
#include "patterns.hpp"
#include "sampling.hpp"
#include "work_stealing.hpp"


namespace pwsim::mimd_detail {

template <class T> void append_pod(std::vector<std::byte>& out, const T& v) {
  const auto* b = reinterpret_cast<const std::byte*>(&v);
  out.insert(out.end(), b, b + sizeof(T));
}
template <class T> T read_pod(const std::vector<std::byte>& in, size_t& off) {
  T v;
  std::memcpy(&v, in.data() + off, sizeof(T));
  off += sizeof(T);
  return v;
}

struct MovedNode {
  OctreeNode node;
  decltype(HeldNode::origin) origin;
};

// The frame's mailboxes on every PE (MimdMachine::set_mailboxes), by index:
// one per halo phase, the samples, the compositing tree, static balancing.
enum Box : uint32_t { box_halo_x, box_halo_y, box_halo_z, box_samples, box_tree, box_balance };
inline const std::vector<std::string>& box_names() {
  static const std::vector<std::string> names{"halo0", "halo1", "halo2", "samples", "tree", "balance"};
  return names;
}

// The tag of a static-balancing transfer (the all-gather's packets carry their round).
constexpr uint32_t transfer_tag = 1u << 30;

// What lives in one PE's memory during the frame.
struct PeState {
  std::vector<HeldNode> work;       // the work list: voxels as 1-voxel nodes (variant 0) or octree nodes
  uint32_t head = 0, tail = 0;      // work[head, tail) not yet taken: the owner takes at head, thieves at tail
  std::vector<SampleRecord> samples; // its screen block, by slot: the samples sent to it
  std::vector<ColumnCA> columns;    // its composited columns (after the tree: the image's, on the front PEs)
  std::vector<std::unique_ptr<Packet>> stash; // packets that came before the one waited for
  double busy_s = 0;                // compute during the rotation
  double done_at_s = 0;             // when its rotation work ended (simulated clock)
  uint32_t items_done = 0;          // work items it sampled (its own and stolen ones)
  uint32_t nodes_before = 0;        // octree nodes it built, before balancing
  uint64_t not_within = 0;          // exact sampling: its points not within their node
  double precomposite_s = 0, merge_s = 0; // pre-compositing: its local compositing, its merge
};

// A PE's rotation output: one sample buffer per destination PE it has
// sampled for (a PE reaches a few of the machine's PEs: the buffers are
// kept for those only, in the order first reached), and its puts in flight.
// With pre-compositing the buffers keep every sample until the rotation's
// end; `plain` counts per destination the records a plain buffer would hold
// (geometric zeros included), to count the messages it would have sent.
// `due` lists the buffers whose count reached `flush_at` since the last
// check (Frame::run_items sends them, in destination order).
struct Outbox {
  struct Dest {
    uint32_t pe = 0;
    std::vector<SampleRecord> buffer;
    uint32_t plain = 0;
  };
  Outbox(uint32_t flush_records, bool keep_all) : flush_at(flush_records), keep(keep_all) {}
  const uint32_t flush_at;
  const bool keep; // pre-compositing: `plain` reaching flush_at is due, not the buffer
  std::vector<Dest> dests;                     // in the order first reached
  std::unordered_map<uint32_t, uint32_t> slot; // destination PE -> its index in dests
  std::vector<uint32_t> due;                   // indices into dests
  uint64_t geometric_zeros = 0; // pre-compositing: samples outside the volume by geometry, kept out
  PendingSends sends;
  void add(uint32_t dst, const SampleRecord& r) {
    const uint32_t i = index(dst);
    Dest& d = dests[i];
    d.buffer.push_back(r);
    ++d.plain;
    if ((keep ? d.plain : d.buffer.size()) == flush_at)
      due.push_back(i);
  }
  void zero(uint32_t dst) {
    const uint32_t i = index(dst);
    if (++dests[i].plain == flush_at)
      due.push_back(i);
    ++geometric_zeros;
  }
  // The indices of `due` (every destination: all) in increasing destination
  // PE, as a loop over every PE would meet them.
  std::vector<uint32_t> in_pe_order(bool all) {
    std::vector<uint32_t> order;
    if (all) {
      order.resize(dests.size());
      std::iota(order.begin(), order.end(), 0u);
    } else {
      order.swap(due);
    }
    std::sort(order.begin(), order.end(), [this](uint32_t a, uint32_t b) { return dests[a].pe < dests[b].pe; });
    return order;
  }

private:
  uint32_t last_pe_ = UINT32_MAX, last_ = 0; // the last destination looked up, and its index
  uint32_t index(uint32_t dst) {
    if (dst == last_pe_)
      return last_;
    const auto [it, fresh] = slot.try_emplace(dst, static_cast<uint32_t>(dests.size()));
    if (fresh)
      dests.push_back({dst, {}, 0});
    last_pe_ = dst;
    last_ = it->second;
    return last_;
  }
};

// Static balancing's all-gathered loads and its plan, which every PE would
// compute alike: kept once for the frame. Each PE writes its own load
// before its first all-gather message, so once any PE has finished the
// all-gather (every other PE's load reached it through the messages) the
// loads are complete; the first PE to get there makes the plan.
struct SharedBalance {
  std::vector<uint64_t> load;          // [pe]
  std::vector<BalanceMove> plan;       // plan_balance(load): donors in increasing PE order
  std::vector<uint32_t> transfers_to;  // [pe]: the moves it receives
  bool planned = false;
};

// Everything the PEs of one frame share: each PE's memory (pe[p]) and the
// frame's constants. Only PE p's actor touches pe[p], except through the
// machine's messages and remote operations (a thief reserves items at its
// victim's tail in a round trip's at_target, then reads them as its remote get).
struct Frame {
  Frame(MimdMachine& m, const FrameScene& s, const std::optional<OctreeVariant>& var, const MimdOptions& mo)
      : machine(m), layout(s.layout), volume(s.volume), classified(s.classified), options(s.options), variant(var),
        threshold(s.threshold), mimd(mo), pes(m.pe_count()), voxels_per_pe(layout.voxels_per_pe()),
        rotation(rotation_matrix(s.view_deg)), centre(volume_centre(layout.vol)),
        assignment(make_assignment(layout.vol, s.view_deg)), filter(options.filter), halo(frame_halo(options, layout)),
        blocks(layout, classified, halo), cost(KernelCosts::from(m.spec())), sample_cycles(cost.sample(options.filter)),
        request_bytes(static_cast<uint64_t>(m.spec().params().remote_request_bytes)), pe(pes) {
    if (options.precomposite) {
      precomposite.pieces_per_pe.assign(pes, 0);
      precomposite.sends_per_pe.assign(pes, 0);
      precomposite.sends_without_per_pe.assign(pes, 0);
    }
  }

  MimdMachine& machine;
  const Layout& layout;
  const Volume& volume;
  const Classified& classified;
  const FrameOptions& options;
  const std::optional<OctreeVariant>& variant;
  const double threshold;
  const MimdOptions& mimd;
  const uint32_t pes, voxels_per_pe;
  const Mat3 rotation;
  const Vec3 centre;
  const Assignment assignment;
  const Filter filter;
  const int64_t halo; // the halo width used: the option, at most a block's smallest side
  // Every PE's block of the classified volume with its halo, as one store
  // of the volume (PeBlocks): a block's halo, once exchanged, holds its
  // neighbours' voxels, which the store holds from the start. The halo
  // exchange's messages carry their bytes on the wire only; no PE reads its
  // halo before its exchange has ended.
  const PeBlocks blocks;
  // The platform's cycle costs, read once (the work loop uses them per item).
  const KernelCosts cost;
  const uint64_t sample_cycles; // one sample with the frame's filter
  const uint64_t request_bytes; // a remote request's bytes (the steal's reservation)

  std::vector<PeState> pe;
  SharedBalance balance;           // static balancing's loads and plan
  PrecompositeReport precomposite; // pre-compositing's counts, per PE and in all
  uint64_t precomposite_zeros = 0;  // pre-compositing: samples zero by geometry, not sent
  // Simulated times of the phase boundaries (PE 0 records them after the barriers).
  double t_preprocessed = 0, t_balance_start = 0, t_rotation_start = 0, t_rotation_end = 0;
  MimdReport report;

  bool octree() const { return variant.has_value(); }
  bool precompositing() const { return options.precomposite; }
  bool balancing(Balancing b) const { return octree() && variant->balancing == b; }
  // A moved node brings its raw voxels; its one sample classifies only the
  // voxels it reads (its filter's taps), not the whole region.
  // With fetched surrounding voxels it carries none: reading its record
  // (3 words) is all.
  uint64_t classify_moved_cycles() const {
    return options.fetch_surrounding ? 3 * cost.memory_word : cost.classify * tap_count(filter);
  }
  // A moved node on the wire: its record, and its surrounding voxels unless
  // they are fetched when a point needs them ([render] surrounding_voxels).
  uint64_t moved_node_bytes(const HeldNode& hn) const {
    return octree_node_bytes + (options.fetch_surrounding ? 0 : region_bytes_raw(hn.node, filter));
  }
  // "stored": the voxels travel with the node; "fetched": none do, and its
  // samples get what the PE's halo'd block lacks by remote get.
  void carry_region(HeldNode& hn) const {
    if (!options.fetch_surrounding)
      pwsim::carry_region(hn, filter);
  }

  // The next packet in `box` that `want` accepts; others wait in the stash.
  template <class Pred> std::unique_ptr<Packet> get_matching(uint32_t p, uint32_t box, Pred want) {
    auto& stash = pe[p].stash;
    for (auto it = stash.begin(); it != stash.end(); ++it)
      if (want(**it)) {
        auto pk = std::move(*it);
        stash.erase(it);
        return pk;
      }
    for (;;) {
      auto pk = machine.get(p, box);
      if (want(*pk))
        return pk;
      stash.push_back(std::move(pk));
    }
  }

  void program(uint32_t p);
  void preprocess(uint32_t p);
  void build_work_list(uint32_t p);
  void exchange_halo(uint32_t p);
  void balance_static(uint32_t p);
  // The all-gather of every PE's load (`own` is p's) in `word`-byte words:
  // its messages, then every PE's load (balance.load, the frame's).
  const std::vector<uint64_t>& gather_loads(uint32_t p, uint64_t own, uint32_t word);
  // The plan of balance.load, made once (after an all-gather has ended).
  const SharedBalance& balance_plan();
  // p's moves as donor: its last nodes, as many as nodes_per_move says.
  void send_nodes(uint32_t p, const std::vector<BalanceMove>& plan, const std::vector<uint64_t>& weights,
                  PendingSends& sends);
  void receive_nodes(uint32_t p, uint32_t transfers);
  void rotate(uint32_t p);
  void take_own_work(uint32_t p, Outbox& out);
  void steal_work(uint32_t p, Outbox& out);
  // A remote fetch-and-add on victim v's tail: the [from, to) reserved (empty: none).
  std::pair<uint32_t, uint32_t> reserve_steal(uint32_t p, uint32_t v);
  // A remote get of v's items [from, to) with their voxels.
  std::vector<HeldNode> fetch_stolen(uint32_t p, uint32_t v, uint32_t from, uint32_t to);
  // Samples list[from, to) and sends the buffers that reached flush_records.
  void run_items(uint32_t p, const std::vector<HeldNode>& list, uint32_t from, uint32_t to, Outbox& out);
  // The cycles the rotation charges for an item (remote fetches apart).
  uint64_t item_cycles(const HeldNode& it) const;
  // Samples item `it` held by p and appends its records; returns the cycles.
  uint64_t process(uint32_t p, const HeldNode& it, Outbox& out);
  // Exact node sampling: every destination point of the node its own value.
  uint64_t process_exact(uint32_t p, const HeldNode& it, Outbox& out);
  // The octree options of this frame's variant for PE p (exact sampling's keep flags in `flags`).
  OctreeOptions octree_options(uint32_t p, const std::vector<uint8_t>& values, std::vector<uint8_t>& flags);
  // The item's sample at `sp` from p's block, remote gets beyond it.
  Voxel2 sample_held(uint32_t p, const HeldNode& it, const SamplePoint& sp);
  // Sends d's buffer (if it holds any) as one message.
  void flush(uint32_t p, Outbox::Dest& d, PendingSends& sends);
  // Pre-compositing: counts the message a plain buffer for d would send now.
  void count_plain(Outbox::Dest& d);
  // Pre-compositing (paper, Figure 4.3): the PE's kept samples composited
  // into ray segments per destination and column, one message per destination.
  void send_segments(uint32_t p, Outbox& out);
  void composite(uint32_t p);
  void receive_samples(uint32_t p);
  // Pre-compositing: the segments received, merged in ray order into p's columns.
  void merge_received(uint32_t p);
  // The binary tree over the z-blocks, from p's composited columns.
  void composite_tree(uint32_t p);
  FrameResult result(double t0);
};

} // namespace pwsim::mimd_detail
