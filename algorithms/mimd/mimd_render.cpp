#include "mimd_render.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <numeric>

#include "errors.hpp"
#include "geometry.hpp"
#include "compositing.hpp"
#include "memory.hpp"
#include "sampling.hpp"
#include "patterns.hpp"

#include <simgrid/s4u/Comm.hpp>

namespace pwsim {

Layout make_mimd_layout(const PlatformSpec& spec, const Dims& vol) {
  const auto per_node = static_cast<uint32_t>(spec.integer("pes_per_node"));
  Layout l;
  l.vol = vol;
  if (!spec.fat_tree()) {
    const auto& t = spec.torus_dims();
    l.blocks = {per_node * t[0], t[1], t[2]};
  } else {
    // No geometry to follow: the most cubic grid of a power-of-two PE count
    // (Bz = 2^floor(k/3), then By, then Bx the larger), as the SIMD layout.
    const auto P = static_cast<uint32_t>(spec.integer("pe_count"));
    if (!std::has_single_bit(P))
      throw InputError(spec.file() + ": a fat-tree platform needs a power-of-two pe_count for its block grid");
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

namespace {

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
  std::array<int64_t, 3> origin;
};

// Everything the PEs of one frame share: what lives in each PE's memory
// (indexed by PE) and the frame's constants. Only PE p's actor touches
// entry p, except through the machine's messages and remote operations.
struct Frame {
  Frame(MimdMachine& mm, const Layout& l, const Volume& v, const Classified& cl, const Vec3& view,
        const FrameOptions& o, const std::optional<OctreeVariant>& var, double thr, const MimdOptions& opts)
      : m(mm), L(l), vol(v), c(cl), opt(o), variant(var), threshold(thr), mo(opts), P(mm.pe_count()),
        V(l.voxels_per_pe()), R(rotation_matrix(view)), ctr(volume_centre(l.vol)), asg(make_assignment(l.vol, view)),
        nearest(o.filter == "nearest"),
        cost{mm.cycles("cycles_classify"), mm.cycles("cycles_shade"), mm.cycles("cycles_octree_node_visit"),
             mm.cycles("cycles_memory_word"), mm.cycles("cycles_vp_loop_iteration"), mm.cycles("cycles_transform"),
             mm.cycles(nearest ? "cycles_nearest_sample" : "cycles_trilinear_sample"), mm.cycles("cycles_atomic_local"),
             mm.cycles("cycles_composite"), static_cast<uint64_t>(mm.spec().integer("remote_request_bytes"))},
        blk(P), items(P), head(P, 0), tail(P, 0), ss(P), col(P), stash(P),
        busy(P, 0), done_at(P, 0), items_done(P, 0), nodes_before(P, 0) {
    h = std::min<int64_t>(opt.halo, std::min({L.sub[0], L.sub[1], L.sub[2]}));
  }

  MimdMachine& m;
  const Layout& L;
  const Volume& vol;
  const Classified& c;
  const FrameOptions& opt;
  const std::optional<OctreeVariant>& variant;
  double threshold;
  const MimdOptions& mo;
  const uint32_t P, V;
  const Mat3 R;
  const Vec3 ctr;
  const Assignment asg;
  const bool nearest;
  int64_t h = 0;
  // The platform's cycle costs, read once (the work loop uses them per item).
  struct Costs {
    uint64_t classify, shade, node_visit, memory_word, loop, transform, sample, atomic_local, composite,
        request_bytes;
  };
  const Costs cost;

  std::vector<LocalBlock> blk;
  std::vector<std::vector<HeldNode>> items; // the work list: voxels as 1-voxel nodes (variant 0) or octree nodes
  std::vector<uint32_t> head, tail;         // [head, tail) not yet taken: the owner takes at head, thieves at tail
  std::vector<std::vector<SampleRecord>> ss;
  std::vector<std::vector<ColumnCA>> col;
  std::vector<std::vector<std::unique_ptr<Packet>>> stash; // packets that came before the one waited for
  std::vector<double> busy, done_at;
  std::vector<uint32_t> items_done;
  double t_pre = 0, t_frame0 = 0, t_rot_end = 0, t_lb0 = 0;
  MimdReport rep;
  std::vector<uint32_t> nodes_before;

  bool octree() const { return variant.has_value(); }
  // A moved node brings its raw voxels; its one sample classifies only the
  // corners it reads (8, or 1 for nearest), not the whole region.
  uint64_t classify_moved_cycles() const { return cost.classify * (nearest ? 1 : 8); }

  // The next packet in `box` that `want` accepts; others wait in the stash.
  template <class Pred> std::unique_ptr<Packet> get_matching(uint32_t p, std::string_view box, Pred want) {
    auto& st = stash[p];
    for (auto it = st.begin(); it != st.end(); ++it)
      if (want(**it)) {
        auto pk = std::move(*it);
        st.erase(it);
        return pk;
      }
    for (;;) {
      auto pk = m.get(p, box);
      if (want(*pk))
        return pk;
      st.push_back(std::move(pk));
    }
  }

  void program(uint32_t p);
  void preprocess(uint32_t p);
  void halo(uint32_t p);
  void balance_static(uint32_t p);
  void rotate(uint32_t p);
  void composite(uint32_t p);
  // The cycles the rotation charges for an item (remote fetches apart).
  uint64_t item_cycles(const HeldNode& it) const;
  // Samples item `it` held by p and appends its records; returns the cycles.
  uint64_t process(uint32_t p, const HeldNode& it, std::vector<std::vector<SampleRecord>>& out);
  void flush(uint32_t p, uint32_t dst, std::vector<SampleRecord>& buf, std::vector<simgrid::s4u::CommPtr>& sends);
};

void Frame::program(uint32_t p) {
  preprocess(p);
  m.barrier(p);
  if (p == 0)
    t_pre = m.now_s();
  if (octree() && variant->balancing == Balancing::static_slack) {
    if (p == 0)
      t_lb0 = m.now_s();
    balance_static(p);
    m.barrier(p);
  }
  if (p == 0)
    t_frame0 = m.now_s();
  rotate(p);
  m.barrier(p); // every PE has waited for its puts: all samples are delivered
  if (p == 0)
    t_rot_end = m.now_s();
  composite(p);
}

void Frame::preprocess(uint32_t p) {
  m.compute(p, cost.classify * V, "classify");
  if (opt.shading)
    m.compute(p, cost.shade * V * std::max<uint32_t>(1, opt.lights), "shade");
  blk[p] = own_block(L, c, p, h);
  halo(p);
  const auto b = L.block_of_pe(p);
  const std::array<int64_t, 3> base{int64_t(b[0]) * L.sub[0], int64_t(b[1]) * L.sub[1], int64_t(b[2]) * L.sub[2]};
  if (octree()) {
    OctreeOptions oo;
    oo.condensation = variant->condensation;
    oo.remove_empty = variant->remove_empty;
    oo.threshold = threshold;
    for (const auto& n : build_octree(quantise_block(vol, L, p), L.sub, oo))
      items[p].push_back({n, {base[0] + n.origin[0], base[1] + n.origin[1], base[2] + n.origin[2]}, {}});
    m.compute(p, cost.node_visit * V, "octree_build");
    nodes_before[p] = static_cast<uint32_t>(items[p].size());
  } else {
    items[p].reserve(V);
    for (uint32_t s = 0; s < V; ++s) {
      const auto q = L.point_of(p, s);
      OctreeNode n;
      n.size = 1;
      items[p].push_back({n, {int64_t(q[0]), int64_t(q[1]), int64_t(q[2])}, {}});
    }
  }
  tail[p] = static_cast<uint32_t>(items[p].size());
  ss[p].assign(V, SampleRecord{0, 0, 0});
}

void Frame::halo(uint32_t p) {
  LocalBlock& lb = blk[p];
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<simgrid::s4u::CommPtr> sends;
    uint32_t expected = 0;
    const std::string box = "halo" + std::to_string(axis);
    for (int sign : {+1, -1}) {
      auto b = L.block_of_pe(p);
      const int64_t nb = int64_t(b[axis]) + sign;
      if (nb < 0 || nb >= L.blocks[axis])
        continue; // the volume's face: the halo stays 0
      ++expected;
      b[axis] = static_cast<uint32_t>(nb);
      const uint32_t dst = L.pe_of_block(b[0], b[1], b[2]);
      const HaloBox hb = halo_send_box(lb, L, axis, sign);
      auto pk = std::make_unique<Packet>();
      append_pod(pk->data, hb);
      for (int64_t z = hb.lo[2]; z < hb.hi[2]; ++z)
        for (int64_t y = hb.lo[1]; y < hb.hi[1]; ++y)
          for (int64_t x = hb.lo[0]; x < hb.hi[0]; ++x)
            append_pod(pk->data, lb.at(x, y, z));
      m.compute(p, cost.memory_word * 2 * hb.count(), "halo_pack");
      const uint64_t bytes = hb.count() * sizeof(Voxel2);
      rep.halo_messages += 1;
      rep.halo_bytes += bytes;
      sends.push_back(m.put(p, dst, box, std::move(pk), bytes, std::string("halo_") + "xyz"[axis]));
    }
    for (uint32_t k = 0; k < expected; ++k) {
      auto pk = m.get(p, box);
      size_t off = 0;
      const auto hb = read_pod<HaloBox>(pk->data, off);
      for (int64_t z = hb.lo[2]; z < hb.hi[2]; ++z)
        for (int64_t y = hb.lo[1]; y < hb.hi[1]; ++y)
          for (int64_t x = hb.lo[0]; x < hb.hi[0]; ++x)
            lb.at(x, y, z) = read_pod<Voxel2>(pk->data, off);
      m.compute(p, cost.memory_word * 2 * hb.count(), "halo_unpack");
    }
    m.wait_sends(p, sends);
  }
}

constexpr uint32_t transfer_tag = 1u << 30;

void Frame::balance_static(uint32_t p) {
  // What is balanced: node counts (the paper's criterion, 32-bit words), or
  // the work the rotation will charge for the nodes (64-bit words).
  const bool by_work = mo.balance_by_work;
  const uint32_t word = by_work ? 8 : 4;
  const auto weight = [&](const HeldNode& hn) { return by_work ? item_cycles(hn) : uint64_t{1}; };
  // All-gather of the loads by recursive doubling: in round r, PE p and
  // PE p ^ 2^r swap the 2^r loads each holds.
  std::vector<uint64_t> load(P, 0);
  for (const auto& hn : items[p])
    load[p] += weight(hn);
  if (by_work)
    m.compute(p, cost.loop * items[p].size(), "lb_weigh");
  for (uint32_t r = 0; (1u << r) < P; ++r) {
    const uint32_t partner = p ^ (1u << r);
    const uint32_t lo = p & ~((1u << r) - 1);
    auto pk = std::make_unique<Packet>();
    pk->tag = r;
    for (uint32_t k = 0; k < (1u << r); ++k)
      append_pod(pk->data, load[lo + k]);
    std::vector<simgrid::s4u::CommPtr> sends;
    rep.balance_messages += 1;
    rep.balance_bytes += uint64_t{word} << r;
    sends.push_back(m.put(p, partner, "balance", std::move(pk), uint64_t{word} << r, "lb_allgather"));
    auto in = get_matching(p, "balance", [&](const Packet& x) { return x.tag == r && x.src == partner; });
    size_t off = 0;
    const uint32_t plo = partner & ~((1u << r) - 1);
    for (uint32_t k = 0; k < (1u << r); ++k)
      load[plo + k] = read_pod<uint64_t>(in->data, off);
    m.wait_sends(p, sends);
  }
  // Every PE computes the same plan: load above the cap goes to the PEs
  // below it, matched in PE order.
  const uint64_t total = std::accumulate(load.begin(), load.end(), uint64_t{0});
  const uint64_t cap = (total + P - 1) / P;
  m.compute(p, cost.loop * P, "lb_plan");
  struct Move {
    uint32_t from, to;
    uint64_t amount;
  };
  std::vector<Move> plan;
  {
    uint32_t r = 0;
    std::vector<uint64_t> have(load);
    for (uint32_t d = 0; d < P; ++d)
      while (have[d] > cap) {
        while (r < P && have[r] >= cap)
          ++r;
        if (r >= P)
          break;
        const uint64_t k = std::min(have[d] - cap, cap - have[r]);
        plan.push_back({d, r, k});
        have[d] -= k;
        have[r] += k;
      }
  }
  std::vector<simgrid::s4u::CommPtr> sends;
  uint32_t incoming = 0;
  for (const auto& mv : plan) {
    if (mv.to == p)
      ++incoming;
    if (mv.from != p)
      continue;
    // The donor's last nodes, as long as taking the next one overshoots the
    // amount by less than stopping would fall short (by count: exactly).
    auto pk = std::make_unique<Packet>();
    pk->tag = transfer_tag;
    uint64_t wire = 0, sent = 0, moved = 0;
    while (!items[p].empty() && sent < mv.amount) {
      const uint64_t w = weight(items[p].back());
      if (sent + w > mv.amount && sent + w - mv.amount >= mv.amount - sent)
        break;
      HeldNode hn = std::move(items[p].back());
      items[p].pop_back();
      append_pod(pk->data, MovedNode{hn.node, hn.origin});
      wire += octree_node_bytes + region_bytes_raw(hn.node);
      sent += w;
      ++moved;
    }
    rep.nodes_moved += moved;
    rep.balance_messages += 1;
    rep.balance_bytes += std::max<uint64_t>(wire, 1);
    sends.push_back(m.put(p, mv.to, "balance", std::move(pk), std::max<uint64_t>(wire, 1), "lb_static"));
  }
  for (uint32_t k = 0; k < incoming; ++k) {
    auto in = get_matching(p, "balance", [](const Packet& x) { return x.tag == transfer_tag; });
    size_t off = 0;
    uint64_t nodes = 0;
    while (off < in->data.size()) {
      const auto mn = read_pod<MovedNode>(in->data, off);
      HeldNode hn{mn.node, mn.origin, {}};
      hn.region = cut_region(c, hn); // the voxels that came with it (the sender's halo'd block)
      ++nodes;
      items[p].push_back(std::move(hn));
    }
    m.compute(p, classify_moved_cycles() * nodes, "lb_unpack");
  }
  m.wait_sends(p, sends);
  tail[p] = static_cast<uint32_t>(items[p].size());
}

uint64_t Frame::item_cycles(const HeldNode& it) const {
  const uint64_t base = cost.loop + cost.transform + cost.sample + 3 * cost.memory_word;
  if (!octree())
    return base; // a voxel: its screen point, its sample, its record
  // A node: its visit and sample, then each voxel's screen point and record.
  return base - 3 * cost.memory_word + cost.node_visit +
         uint64_t{it.node.voxels()} * (cost.transform + 3 * cost.memory_word);
}

uint64_t Frame::process(uint32_t p, const HeldNode& it, std::vector<std::vector<SampleRecord>>& out) {
  const uint64_t cyc = item_cycles(it);
  SamplePoint sp;
  ScreenTarget only{};
  if (!octree()) {
    // Variant 0: the voxel computes its assigned screen point.
    const auto q = it.origin;
    const uint32_t s = asg.ss_of_voxel[linear_index(L.vol, uint32_t(q[0]), uint32_t(q[1]), uint32_t(q[2]))];
    const uint32_t sx = s % L.vol[0], sy = (s / L.vol[0]) % L.vol[1], sz = s / (L.vol[0] * L.vol[1]);
    only = {L.pe_of_point(sx, sy, sz), L.slot_of_point(sx, sy, sz)};
    sp = sample_point(L, backward_map(R, ctr, {double(sx), double(sy), double(sz)}), nearest);
  } else {
    sp = node_sample_point(L, R, ctr, it, nearest);
  }
  Voxel2 v{0, 0};
  if (!it.region.empty()) {
    v = sample_region(it, sp, nearest);
  } else if (sp.inside) {
    std::array<Voxel2, 8> corner{};
    for (int k = 0; k < (nearest ? 1 : 8); ++k) {
      const int64_t x = sp.base[0] + (k & 1), y = sp.base[1] + ((k >> 1) & 1), z = sp.base[2] + ((k >> 2) & 1);
      if (x >= L.vol[0] || y >= L.vol[1] || z >= L.vol[2])
        continue; // beyond the far face: weight 0
      if (blk[p].contains(x, y, z)) {
        corner[k] = blk[p].at(x, y, z);
        continue;
      }
      // Beyond the halo: a remote get from the owner.
      const uint64_t gi = linear_index(c.dims, uint32_t(x), uint32_t(y), uint32_t(z));
      m.round_trip(p, L.pe_of_point(uint32_t(x), uint32_t(y), uint32_t(z)), sizeof(Voxel2), nullptr,
                   "neighbour_fetch");
      corner[k] = {c.opacity[gi], c.intensity[gi]};
      ++rep.remote_fetches;
    }
    v = interpolate(sp, corner, nearest);
  }
  if (!octree()) {
    out[only.pe].push_back({v.i, v.a, only.slot});
    return cyc;
  }
  for (uint32_t k = 0; k < it.node.voxels(); ++k) {
    const auto q = node_voxel(it, k);
    const ScreenTarget t = screen_target(L, asg.ss_of_voxel, q[0], q[1], q[2]);
    out[t.pe].push_back({v.i, v.a, t.slot});
  }
  return cyc;
}

void Frame::flush(uint32_t p, uint32_t dst, std::vector<SampleRecord>& buf,
                  std::vector<simgrid::s4u::CommPtr>& sends) {
  if (buf.empty())
    return;
  auto pk = std::make_unique<Packet>();
  pk->data.resize(buf.size() * sizeof(SampleRecord));
  std::memcpy(pk->data.data(), buf.data(), pk->data.size());
  const uint64_t wire = buf.size() * uint64_t{sample_wire_bytes};
  rep.sample_messages += 1;
  rep.sample_bytes += wire;
  rep.sample_records += buf.size();
  sends.push_back(m.put(p, dst, "samples", std::move(pk), wire, "sample_send"));
  buf.clear();
}

void Frame::rotate(uint32_t p) {
  const double busy0 = m.pe_stats()[p].compute_s;
  std::vector<std::vector<SampleRecord>> out(P);
  std::vector<simgrid::s4u::CommPtr> sends;
  const auto run_items = [&](const std::vector<HeldNode>& list, uint32_t from, uint32_t to) {
    uint64_t cyc = 0;
    for (uint32_t i = from; i < to; ++i) {
      cyc += process(p, list[i], out);
      ++items_done[p];
    }
    m.compute(p, cyc, "rotation");
    for (uint32_t d = 0; d < P; ++d)
      if (out[d].size() >= mo.flush_records)
        flush(p, d, out[d], sends);
  };
  // Own work, own_chunk items per local fetch-and-increment.
  for (;;) {
    m.compute(p, cost.atomic_local, "work_counter");
    const uint32_t from = head[p];
    const uint32_t to = std::min(tail[p], from + std::max<uint32_t>(1, mo.own_chunk));
    if (from >= to)
      break;
    head[p] = to;
    run_items(items[p], from, to);
  }
  // Stealing.
  if (octree() && variant->balancing == Balancing::dynamic && P > 1) {
    SplitMix64 rng(mo.seed * 0x9E3779B97F4A7C15ull + p);
    uint32_t failures = 0;
    int64_t last_victim = -1;
    while (failures < mo.steal_attempts) {
      uint32_t v = last_victim >= 0 ? static_cast<uint32_t>(last_victim) : static_cast<uint32_t>(rng.below(P - 1));
      if (last_victim < 0 && v >= p)
        ++v; // anyone but itself
      uint32_t from = 0, to = 0;
      m.round_trip(p, v, cost.request_bytes,
                   [&] {
                     const uint32_t avail = tail[v] > head[v] ? tail[v] - head[v] : 0;
                     if (avail < 2)
                       return; // the victim keeps its last item
                     const uint32_t k = std::min(mo.steal_chunk, avail / 2);
                     to = tail[v];
                     from = to - k;
                     tail[v] = from;
                   },
                   "steal_reserve");
      if (from == to) {
        ++failures;
        ++rep.failed_probes;
        last_victim = -1;
        continue;
      }
      failures = 0;
      last_victim = v;
      std::vector<HeldNode> got;
      uint64_t wire = 0;
      for (uint32_t i = from; i < to; ++i) {
        HeldNode hn = items[v][i];
        hn.region = cut_region(c, hn); // read from the victim's halo'd block
        wire += octree_node_bytes + region_bytes_raw(hn.node);
        got.push_back(std::move(hn));
      }
      m.round_trip(p, v, wire, nullptr, "steal_get");
      m.compute(p, classify_moved_cycles() * got.size(), "steal_unpack");
      ++rep.steals;
      rep.items_stolen += got.size();
      rep.steal_bytes += wire;
      run_items(got, 0, static_cast<uint32_t>(got.size()));
    }
  }
  for (uint32_t d = 0; d < P; ++d)
    flush(p, d, out[d], sends);
  busy[p] = m.pe_stats()[p].compute_s - busy0;
  done_at[p] = m.now_s();
  m.wait_sends(p, sends);
}

void Frame::composite(uint32_t p) {
  // The samples that reached this PE (all delivered: the barrier came after every PE's sends).
  while (m.ready(p, "samples")) {
    auto pk = m.get(p, "samples");
    const size_t n = pk->data.size() / sizeof(SampleRecord);
    std::vector<SampleRecord> rec(n);
    std::memcpy(rec.data(), pk->data.data(), pk->data.size());
    for (const auto& r : rec)
      ss[p][r.slot] = r;
    m.compute(p, cost.memory_word * 3 * n, "sample_unpack");
  }
  uint64_t done = 0;
  col[p] = composite_columns(L, ss[p], opt.early_termination, &done);
  m.compute(p, cost.composite * (opt.early_termination < 1.0 ? done : uint64_t{V}), "composite_local");
  const uint32_t cols = L.sub[0] * L.sub[1];
  const auto b = L.block_of_pe(p);
  for (uint32_t span = 1; span < L.blocks[2]; span *= 2) {
    if (b[2] % (2 * span) == span) {
      const uint32_t front = L.pe_of_block(b[0], b[1], b[2] - span);
      auto pk = std::make_unique<Packet>();
      pk->tag = span;
      pk->data.resize(cols * sizeof(ColumnCA));
      std::memcpy(pk->data.data(), col[p].data(), pk->data.size());
      std::vector<simgrid::s4u::CommPtr> sends{
          m.put(p, front, "tree", std::move(pk), cols * sizeof(ColumnCA), "composite_tree")};
      m.wait_sends(p, sends);
      return; // its columns are in front now
    }
    if (b[2] % (2 * span) == 0 && b[2] + span < L.blocks[2]) {
      const uint32_t back = L.pe_of_block(b[0], b[1], b[2] + span);
      auto pk = get_matching(p, "tree", [&](const Packet& x) { return x.src == back && x.tag == span; });
      std::vector<ColumnCA> bc(cols);
      std::memcpy(bc.data(), pk->data.data(), pk->data.size());
      combine_columns(col[p], bc, opt.early_termination);
      m.compute(p, cost.composite * cols, "composite_tree");
    }
  }
}

} // namespace

FrameResult render_mimd(Simulation& sim, const Layout& L, const Volume& vol, const Classified& c, const Vec3& view_deg,
                        const FrameOptions& opt, const std::optional<OctreeVariant>& variant, double threshold,
                        const MimdOptions& mo, MimdReport* report) {
  MimdMachine& m = sim.mimd_machine();
  if (opt.precomposite)
    throw InputError("pre-compositing is a SIMD variant; on a MIMD platform every PE already sends one message per "
                     "destination (use variant 0-5 or dynamic)");
  if (variant && variant->balancing == Balancing::static_slack && !std::has_single_bit(m.pe_count()))
    throw InputError("static balancing on a MIMD platform needs a power-of-two PE count (recursive doubling)");
  if (mo.flush_records == 0 || mo.steal_chunk == 0)
    throw InputError("MIMD options: flush_records and steal_chunk must be at least 1");
  Frame f(m, L, vol, c, view_deg, opt, variant, threshold, mo);
  {
    uint64_t pending = uint64_t{L.voxels_per_pe()} * sizeof(SampleRecord);
    const MemoryUse mu = frame_memory(L, f.h, c.byte_valued, pending);
    const auto mem = static_cast<uint64_t>(m.spec().integer("pe_memory_bytes"));
    if (mu.total() > mem)
      throw InputError("the frame needs " + std::to_string(mu.total()) + " bytes on a PE but " + m.spec().file() +
                       " gives pe_memory_bytes = " + std::to_string(mem));
  }
  m.clear_stats();
  const double t0 = m.now_s();
  sim.run_mimd([&f](MimdMachine&, uint32_t pe) { f.program(pe); });
  double t_end = t0;
  for (const auto& s : m.pe_stats())
    t_end = std::max(t_end, s.finish_s);

  FrameResult r;
  r.halo_used = static_cast<uint32_t>(f.h);
  r.schedule = variant && variant->balancing == Balancing::dynamic ? "work list + stealing" : "work list";
  r.preprocessing_s = f.t_pre - t0;
  r.rotation_s = f.t_rot_end - f.t_frame0;
  r.compositing_s = t_end - f.t_rot_end;
  r.image = image_from_roots(L, f.col);
  r.sample_sends.messages = f.rep.sample_messages;
  r.sample_sends.bytes = f.rep.sample_bytes;
  r.remote_fetches = f.rep.remote_fetches;
  r.pe_memory_bytes = frame_memory(L, f.h, c.byte_valued, uint64_t{L.voxels_per_pe()} * sizeof(SampleRecord)).total();

  MimdReport& rep = f.rep;
  rep.octree = variant.has_value();
  rep.seed = mo.seed;
  rep.static_balance_s = variant && variant->balancing == Balancing::static_slack ? f.t_frame0 - f.t_lb0 : 0.0;
  rep.rotation_busy_s = f.busy;
  rep.items_done = f.items_done;
  rep.rotation_done_s.resize(f.P);
  for (uint32_t p = 0; p < f.P; ++p)
    rep.rotation_done_s[p] = f.done_at[p] - f.t_frame0;
  rep.busy_max_s = *std::max_element(f.busy.begin(), f.busy.end());
  rep.busy_mean_s = std::accumulate(f.busy.begin(), f.busy.end(), 0.0) / f.P;
  rep.done_min_s = *std::min_element(rep.rotation_done_s.begin(), rep.rotation_done_s.end());
  rep.done_max_s = *std::max_element(rep.rotation_done_s.begin(), rep.rotation_done_s.end());
  for (uint32_t p = 0; p < f.P; ++p)
    rep.items_total += f.items_done[p];
  if (variant) {
    auto& n = rep.nodes;
    n.nodes_per_pe_before = f.nodes_before;
    n.nodes_per_pe_after = f.items_done;
    n.nodes_total = std::accumulate(f.nodes_before.begin(), f.nodes_before.end(), uint64_t{0});
    n.max_per_pe_before = *std::max_element(f.nodes_before.begin(), f.nodes_before.end());
    n.max_per_pe_after = *std::max_element(f.items_done.begin(), f.items_done.end());
  }
  if (report)
    *report = std::move(rep);
  return r;
}

} // namespace pwsim
