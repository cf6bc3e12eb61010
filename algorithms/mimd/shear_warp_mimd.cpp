#include "shear_warp_mimd.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <string>

#include "errors.hpp"
#include "kernel_costs.hpp"
#include "mimd_machine.hpp"
#include "sampling.hpp"
#include "shear_warp_smp.hpp"

namespace pwsim {

namespace {

// Pixels [u0, u1) x [v0, v1) of the intermediate image.
struct Box {
  int64_t u0 = 0, u1 = 0, v0 = 0, v1 = 0;
  bool empty() const { return u1 <= u0 || v1 <= v0; }
  uint64_t pixels() const { return empty() ? 0 : uint64_t(u1 - u0) * uint64_t(v1 - v0); }
};

Box merged(const Box& a, const Box& b) {
  if (a.empty())
    return b;
  if (b.empty())
    return a;
  return {std::min(a.u0, b.u0), std::max(a.u1, b.u1), std::min(a.v0, b.v0), std::max(a.v1, b.v1)};
}

// The pixels slices t_begin .. t_end - 1 can write: each slice's samples
// inside the slice (composite_slices' ranges), as one box.
Box footprint(const ShearWarpFactors& f, const Dims& d, uint32_t t_begin, uint32_t t_end) {
  Box b;
  const int64_t ni = d[f.axis_i], nj = d[f.axis_j];
  for (uint32_t t = t_begin; t < t_end; ++t) {
    const uint32_t n = f.slice_at(t);
    const double sx = f.offset[0] + f.shear[0] * n, sy = f.offset[1] + f.shear[1] * n;
    const auto fx0 = static_cast<int64_t>(std::floor(sx)), fy0 = static_cast<int64_t>(std::floor(sy));
    const int64_t ux = sx > double(fx0) ? 1 : 0, vy = sy > double(fy0) ? 1 : 0;
    const Box s{std::max<int64_t>(-fx0, 0), std::min<int64_t>(ni - fx0 - ux, f.width),
                std::max<int64_t>(-fy0, 0), std::min<int64_t>(nj - fy0 - vy, f.height)};
    b = merged(b, s);
  }
  return b;
}

uint32_t slab_begin(uint32_t p, uint32_t pes, uint32_t slices) {
  return static_cast<uint32_t>(uint64_t{p} * slices / pes);
}

constexpr uint64_t wire_bytes_per_pixel = 8; // C and A as float32
constexpr uint64_t wire_header_bytes = 16;   // the box, four 32-bit numbers

// A partial's pixels in a box, as the message carries them (doubles: the
// receiver composites exactly what the sender holds).
std::vector<std::byte> encode(const IntermediateImage& img, const Box& b) {
  std::vector<std::byte> out(b.pixels() * 2 * sizeof(double) + 4 * sizeof(int64_t));
  const int64_t head[4] = {b.u0, b.u1, b.v0, b.v1};
  std::memcpy(out.data(), head, sizeof head);
  std::byte* w = out.data() + sizeof head;
  for (int64_t v = b.v0; v < b.v1; ++v)
    for (int64_t u = b.u0; u < b.u1; ++u) {
      const uint64_t px = uint64_t(v) * img.width + uint64_t(u);
      std::memcpy(w, &img.c[px], sizeof(double));
      std::memcpy(w + sizeof(double), &img.a[px], sizeof(double));
      w += 2 * sizeof(double);
    }
  return out;
}

// The received partial composited behind `front`; returns its box.
Box composite_received(IntermediateImage& front, const std::vector<std::byte>& data) {
  int64_t head[4];
  std::memcpy(head, data.data(), sizeof head);
  const Box b{head[0], head[1], head[2], head[3]};
  const std::byte* r = data.data() + sizeof head;
  for (int64_t v = b.v0; v < b.v1; ++v)
    for (int64_t u = b.u0; u < b.u1; ++u) {
      double c, a;
      std::memcpy(&c, r, sizeof c);
      std::memcpy(&a, r + sizeof(double), sizeof a);
      r += 2 * sizeof(double);
      const uint64_t px = uint64_t(v) * front.width + uint64_t(u);
      const double t = 1 - front.a[px];
      front.c[px] += t * c;
      front.a[px] += t * a;
    }
  return b;
}

uint32_t tree_levels(uint32_t pes) {
  uint32_t l = 0;
  while ((uint64_t{1} << l) < pes)
    ++l;
  return l;
}

constexpr uint64_t voxel_wire_bytes = sizeof(Voxel2); // a redistributed voxel: opacity and intensity, float32

// The voxels block PE q holds of slab PE p's slices: the block's extent
// along the principal axis met with the slab's slices, times its extents
// along the other two.
uint64_t shared_voxels(const ShearWarpFactors& f, const Layout& L, uint32_t pes, uint32_t q, uint32_t p) {
  const uint32_t ta = slab_begin(p, pes, f.slices), tb = slab_begin(p + 1, pes, f.slices);
  const uint32_t lo = f.ascending ? ta : f.slices - tb, hi = f.ascending ? tb : f.slices - ta;
  const int k = f.principal;
  const uint32_t b0 = L.block_of_pe(q)[k] * L.sub[k], b1 = b0 + L.sub[k];
  const uint32_t n0 = std::max(lo, b0), n1 = std::min(hi, b1);
  return n1 > n0 ? uint64_t{n1 - n0} * L.sub[f.axis_i] * L.sub[f.axis_j] : 0;
}

// What the frame takes of the render settings: refused when set to what it
// has no use for.
void refuse_unread_settings(const FrameOptions& o) {
  const FrameOptions d;
  const char* what = o.filter != d.filter         ? "a filter (its slices and warp are bilinear by definition)"
                     : o.table_shading            ? "table shading (no shading table is built)"
                     : o.precomposite             ? "pre-compositing"
                     : o.exact_node_sampling      ? "node_sampling = \"exact\" (it has no octree)"
                     : o.nodes_by_size            ? "node_order = \"size\" (it has no octree)"
                     : o.fetch_surrounding        ? "surrounding_voxels = \"fetched\" (it has no octree)"
                                                  : nullptr;
  if (what)
    throw InputError(std::string("variant shear-warp has no use for ") + what +
                     "; it reads the scene's early_termination and shading only");
}

// The messages and bytes a frame's sends carried.
struct SendCount {
  uint64_t messages = 0, bytes = 0;
};

// A MimdReport of the frame's sends and its rotation: per PE, the compute
// time, when its rotation ended (from the rotation's start) and its items,
// with their summaries.
MimdReport rotation_report(const SendCount& sent, std::vector<double> busy, std::vector<double> done,
                           std::vector<uint32_t> items) {
  MimdReport rep;
  rep.sample_messages = sent.messages;
  rep.sample_bytes = sent.bytes;
  rep.items_total = std::accumulate(items.begin(), items.end(), uint64_t{0});
  rep.busy_max_s = *std::max_element(busy.begin(), busy.end());
  rep.busy_mean_s = std::accumulate(busy.begin(), busy.end(), 0.0) / static_cast<double>(busy.size());
  rep.done_min_s = *std::min_element(done.begin(), done.end());
  rep.done_max_s = *std::max_element(done.begin(), done.end());
  rep.rotation_busy_s = std::move(busy);
  rep.rotation_done_s = std::move(done);
  rep.items_done = std::move(items);
  return rep;
}

// The set-up's exchange on PE p: it sends every other PE the part of its
// resident block that lies in that PE's slab (a message each, packed at
// two memory words a voxel) and unpacks the parts of its own slab.
void redistribute(MimdMachine& mm, uint32_t p, const ShearWarpFactors& f, const Layout& L, const KernelCosts& k) {
  const uint32_t pes = mm.pe_count();
  PendingSends moved;
  uint32_t expected = 0;
  for (uint32_t to = 0; to < pes; ++to) {
    if (to == p)
      continue;
    expected += shared_voxels(f, L, pes, to, p) > 0 ? 1 : 0;
    const uint64_t n = shared_voxels(f, L, pes, p, to);
    if (n == 0)
      continue;
    mm.compute(p, k.memory_word * 2 * n, "sw_pack");
    auto pkt = std::make_unique<Packet>(); // the voxels are the classified volume's (every PE reads it)
    pkt->src = p;
    pkt->tag = static_cast<uint32_t>(n);
    mm.put(p, to, 0, std::move(pkt), n * voxel_wire_bytes, "sw_redistribute", moved);
  }
  for (uint32_t i = 0; i < expected; ++i) {
    const auto pkt = mm.get(p, 0);
    mm.compute(p, k.memory_word * 2 * uint64_t{pkt->tag}, "sw_unpack");
  }
  mm.wait_sends(p, moved);
}

// The binary tree's compositing on PE p, whose partial covers `mine`: at
// level l (s = 2^l) a PE with p % 2s == 0 composites the partial of p + s
// behind its own; any other sends its partial to p - s and is done (false).
// True on PE 0, which then holds the whole intermediate image.
template <class Hold>
bool composite_up_the_tree(MimdMachine& mm, uint32_t p, const KernelCosts& k, IntermediateImage& part,
                           const Hold& hold, Box mine, SendCount& sent) {
  const uint32_t pes = mm.pe_count();
  for (uint32_t s = 1, level = 0; s < pes; s *= 2, ++level) {
    if (p % (2 * s) == 0) {
      if (p + s >= pes)
        continue;
      const auto pkt = mm.get(p, level + 1);
      hold();
      const Box theirs = composite_received(part, pkt->data);
      mm.compute(p, theirs.pixels() * k.composite, "sw_over");
      mine = merged(mine, theirs);
    } else {
      auto pkt = std::make_unique<Packet>();
      pkt->src = p;
      pkt->tag = level;
      pkt->data = encode(part, mine);
      const uint64_t wire = wire_header_bytes + mine.pixels() * wire_bytes_per_pixel;
      PendingSends sends;
      mm.put(p, p - s, level + 1, std::move(pkt), wire, "sw_partial", sends);
      ++sent.messages;
      sent.bytes += wire;
      mm.wait_sends(p, sends);
      return false;
    }
  }
  return true;
}

// The rows on a bus platform: Lacroute's shared-memory formulation
// (shear_warp_smp.hpp), its scanline tasks a PE's items. The volume is
// classified in the shared memory before the frame, as in the rates the
// formulation is set against, so the frame has no set-up of its own.
FrameResult render_on_bus(Simulation& sim, const FrameScene& scene, MimdReport* report, bool rle) {
  ShearWarpSmpOptions o;
  o.render.rle = rle;
  o.render.termination = scene.options.early_termination;
  ShearWarpSmpReport smp;
  FrameResult r = render_shear_warp_smp(sim, scene.classified, scene.view_deg, o, &smp);
  if (report) {
    const MimdMachine& m = sim.mimd_machine();
    const uint32_t pes = m.pe_count();
    std::vector<double> busy(pes);
    for (uint32_t p = 0; p < pes; ++p)
      busy[p] = m.pe_time(p, {phase::rotation}).work;
    // The barrier ends every PE's scanlines at once.
    *report = rotation_report(SendCount{smp.bus_transfers, smp.bus_bytes}, std::move(busy),
                              std::vector<double>(pes, r.rotation_s), std::move(smp.scanline_tasks_taken));
  }
  return r;
}

} // namespace

ShearWarpTree shear_warp_tree(const ShearWarpFactors& f, const Dims& dims, uint32_t pes) {
  std::vector<Box> box(pes);
  for (uint32_t p = 0; p < pes; ++p)
    box[p] = footprint(f, dims, slab_begin(p, pes, f.slices), slab_begin(p + 1, pes, f.slices));
  ShearWarpTree t;
  for (uint32_t s = 1; s < pes; s *= 2)
    for (uint32_t p = 0; p + s < pes; p += 2 * s) {
      ++t.messages;
      t.bytes += wire_header_bytes + box[p + s].pixels() * wire_bytes_per_pixel;
      box[p] = merged(box[p], box[p + s]);
    }
  return t;
}

ShearWarpRedistribution shear_warp_redistribution(const ShearWarpFactors& f, const Layout& L, uint32_t pes) {
  ShearWarpRedistribution r;
  for (uint32_t q = 0; q < pes; ++q)
    for (uint32_t p = 0; p < pes; ++p) {
      const uint64_t n = shared_voxels(f, L, pes, q, p);
      if (p == q) {
        r.voxels_kept += n;
      } else if (n > 0) {
        ++r.messages;
        r.bytes += n * voxel_wire_bytes;
      }
    }
  return r;
}

FrameResult render_shear_warp_mimd(Simulation& sim, const FrameScene& scene, MimdReport* report, bool rle) {
  MimdMachine& m = sim.mimd_machine();
  const uint32_t pes = m.pe_count();
  const Classified& c = scene.classified;
  const FrameOptions& opt = scene.options;
  const Layout& L = scene.layout;
  refuse_unread_settings(opt);
  if (sim.spec().bus())
    return render_on_bus(sim, scene, report, rle);
  const uint64_t blocks = uint64_t{L.blocks[0]} * L.blocks[1] * L.blocks[2];
  if (blocks != pes)
    throw std::logic_error("shear-warp: the resident layout has " + std::to_string(blocks) + " blocks, the machine " +
                           std::to_string(pes) + " PEs");
  const ShearWarpFactors f = shear_warp_factors(c.dims, scene.view_deg);
  const KernelCosts k = KernelCosts::from(m.spec());
  // The paper's count: a bilinear sample 3 multiplies, a trilinear one 7.
  const uint64_t bilinear = (k.trilinear_sample * 3 + 6) / 7;
  ShearWarpOptions o;
  o.termination = opt.early_termination;
  o.rle = rle;
  std::optional<SliceRuns> runs; // the runs of every slice, made once: each PE reads its slab's
  if (rle)
    runs.emplace(c, f);
  const uint32_t levels = tree_levels(pes);
  std::vector<std::string> boxes{"sw_redistribute"}; // box 0; the tree's level l is box l + 1
  for (uint32_t l = 0; l < std::max<uint32_t>(levels, 1); ++l)
    boxes.push_back("sw_partial_" + std::to_string(l));
  m.set_mailboxes(boxes);
  m.clear_stats();
  const double t0 = m.now_s();
  const uint64_t block_voxels = L.voxels_per_pe();
  const uint64_t shade = opt.shading ? k.shade * std::max<uint32_t>(1, opt.lights) : 0;
  double t_pre = t0;
  std::vector<double> slab_done(pes, t0), busy(pes, 0);
  std::vector<uint32_t> samples(pes, 0);
  SendCount sent;
  Image image;
  sim.run_mimd([&](MimdMachine& mm, uint32_t p) {
    // Set-up: classify the resident block, send each slab its part of it.
    mm.set_phase(p, phase::preprocessing);
    mm.compute(p, (k.classify + shade) * block_voxels, opt.shading ? "classify_shade" : "classify");
    redistribute(mm, p, f, L, k);
    const uint32_t ta = slab_begin(p, pes, f.slices), tb = slab_begin(p + 1, pes, f.slices);
    const uint64_t slab_voxels = uint64_t{tb - ta} * c.dims[f.axis_i] * c.dims[f.axis_j];
    uint64_t slab_runs = 0;
    if (rle) {
      for (uint32_t t = ta; t < tb; ++t)
        for (uint32_t row = 0; row < c.dims[f.axis_j]; ++row)
          slab_runs += runs->row(f.slice_at(t), row).size();
      mm.compute(p, k.memory_word * slab_voxels, "sw_rle_encode");
    }
    mm.barrier(p);
    if (p == 0)
      t_pre = mm.now_s();
    mm.set_phase(p, phase::rotation); // every PE leaves the barrier at once
    // A PE's partial is made when it first holds something (a slab, or a
    // partial received): beyond S PEs most slabs are empty, and a
    // whole-image partial on every PE would be P images on the host.
    IntermediateImage part;
    const auto hold = [&part, &f] {
      if (part.width == 0)
        part = IntermediateImage(f.width, f.height);
    };
    ShearWarpStats st;
    if (tb > ta) {
      hold();
      composite_slices(c, f, o, ta, tb, part, runs ? &*runs : nullptr, &st);
    }
    const double before = mm.now_s();
    mm.compute(p, st.samples * (bilinear + k.composite) + slab_runs * 2 * k.memory_word, "sw_slab");
    busy[p] = mm.now_s() - before;
    samples[p] = static_cast<uint32_t>(st.samples);
    slab_done[p] = mm.now_s();
    mm.set_phase(p, phase::compositing);
    if (!composite_up_the_tree(mm, p, k, part, hold, footprint(f, c.dims, ta, tb), sent))
      return;
    // PE 0: the whole intermediate image; the warp.
    hold();
    image = warp_intermediate(part, f, c.dims);
    mm.compute(p, uint64_t{c.dims[0]} * c.dims[1] * bilinear, "sw_warp");
  });
  double t_end = t0;
  for (const auto& s : m.pe_stats())
    t_end = std::max(t_end, s.finish_s);
  const double t_slabs = *std::max_element(slab_done.begin(), slab_done.end());
  FrameResult r;
  r.image = std::move(image);
  r.schedule = rle ? "slabs, run-length skipping, binary-tree compositing" : "slabs, binary-tree compositing";
  r.preprocessing_s = t_pre - t0;
  r.rotation_s = t_slabs - t_pre;
  r.compositing_s = t_end - t_slabs;
  r.sample_sends.messages = sent.messages;
  r.sample_sends.bytes = sent.bytes;
  // The resident block and a slab's voxels (opacity and intensity,
  // float32), and two partials (doubles).
  const uint64_t most_slab = uint64_t(slab_begin(1, pes, f.slices) + 1) * c.dims[f.axis_i] * c.dims[f.axis_j];
  r.pe_memory_bytes = (block_voxels + most_slab) * voxel_wire_bytes + 2 * uint64_t{f.width} * f.height * 16;
  if (report) {
    std::vector<double> done(pes);
    for (uint32_t p = 0; p < pes; ++p)
      done[p] = slab_done[p] - t_pre;
    *report = rotation_report(sent, std::move(busy), std::move(done), std::move(samples));
  }
  return r;
}

FrameResult render_shear_warp_mimd(Simulation& sim, const Classified& c, const Vec3& view_deg, const FrameOptions& opt,
                                   MimdReport* report) {
  const Layout resident = make_mimd_layout(sim.spec(), c.dims);
  const Volume unread; // the frame reads the classified volume only
  return render_shear_warp_mimd(sim, FrameScene{resident, unread, c, view_deg, opt}, report);
}

} // namespace pwsim
