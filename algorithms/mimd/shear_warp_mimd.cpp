#include "shear_warp_mimd.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <string>

#include "kernel_costs.hpp"
#include "mimd_machine.hpp"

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

FrameResult render_shear_warp_mimd(Simulation& sim, const Classified& c, const Vec3& view_deg,
                                   const FrameOptions& opt, MimdReport* report) {
  MimdMachine& m = sim.mimd_machine();
  const uint32_t pes = m.pe_count();
  const ShearWarpFactors f = shear_warp_factors(c.dims, view_deg);
  const KernelCosts k = KernelCosts::from(m.spec());
  // The paper's count: a bilinear sample 3 multiplies, a trilinear one 7.
  const uint64_t bilinear = (k.trilinear_sample * 3 + 6) / 7;
  ShearWarpOptions o;
  o.termination = opt.early_termination;
  const uint32_t levels = tree_levels(pes);
  std::vector<std::string> boxes;
  for (uint32_t l = 0; l < std::max<uint32_t>(levels, 1); ++l)
    boxes.push_back("sw_partial_" + std::to_string(l));
  m.set_mailboxes(boxes);
  m.clear_stats();
  const double t0 = m.now_s();
  std::vector<double> slab_done(pes, t0), busy(pes, 0);
  std::vector<uint32_t> samples(pes, 0);
  uint64_t messages = 0, bytes = 0;
  Image image;
  sim.run_mimd([&](MimdMachine& mm, uint32_t p) {
    mm.set_phase(p, phase::rotation);
    const uint32_t ta = slab_begin(p, pes, f.slices), tb = slab_begin(p + 1, pes, f.slices);
    IntermediateImage part(f.width, f.height);
    ShearWarpStats st;
    composite_slices(c, f, o, ta, tb, part, nullptr, &st);
    const double before = mm.now_s();
    mm.compute(p, st.samples * (bilinear + k.composite), "sw_slab");
    busy[p] = mm.now_s() - before;
    samples[p] = static_cast<uint32_t>(st.samples);
    slab_done[p] = mm.now_s();
    mm.set_phase(p, phase::compositing);
    Box mine = footprint(f, c.dims, ta, tb);
    for (uint32_t s = 1, level = 0; s < pes; s *= 2, ++level) {
      if (p % (2 * s) == 0) {
        if (p + s >= pes)
          continue;
        const auto pkt = mm.get(p, level);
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
        mm.put(p, p - s, level, std::move(pkt), wire, "sw_partial", sends);
        ++messages;
        bytes += wire;
        mm.wait_sends(p, sends);
        return;
      }
    }
    // PE 0: the whole intermediate image; the warp.
    image = warp_intermediate(part, f, c.dims);
    mm.compute(p, uint64_t{c.dims[0]} * c.dims[1] * bilinear, "sw_warp");
  });
  double t_end = t0;
  for (const auto& s : m.pe_stats())
    t_end = std::max(t_end, s.finish_s);
  const double t_slabs = *std::max_element(slab_done.begin(), slab_done.end());
  FrameResult r;
  r.image = std::move(image);
  r.schedule = "slabs, binary-tree compositing";
  r.rotation_s = t_slabs - t0;
  r.compositing_s = t_end - t_slabs;
  r.sample_sends.messages = messages;
  r.sample_sends.bytes = bytes;
  // A slab's voxels (opacity and intensity, float32) and two partials (doubles).
  const uint64_t slab_voxels = uint64_t(slab_begin(1, pes, f.slices) + 1) * c.dims[f.axis_i] * c.dims[f.axis_j];
  r.pe_memory_bytes = slab_voxels * 8 + 2 * uint64_t{f.width} * f.height * 16;
  if (report) {
    MimdReport& rep = *report;
    rep = MimdReport{};
    rep.sample_messages = messages;
    rep.sample_bytes = bytes;
    rep.rotation_busy_s = busy;
    rep.rotation_done_s.resize(pes);
    for (uint32_t p = 0; p < pes; ++p)
      rep.rotation_done_s[p] = slab_done[p] - t0;
    rep.items_done = samples;
    rep.items_total = std::accumulate(samples.begin(), samples.end(), uint64_t{0});
    rep.busy_max_s = *std::max_element(busy.begin(), busy.end());
    rep.busy_mean_s = std::accumulate(busy.begin(), busy.end(), 0.0) / pes;
    rep.done_min_s = *std::min_element(rep.rotation_done_s.begin(), rep.rotation_done_s.end());
    rep.done_max_s = *std::max_element(rep.rotation_done_s.begin(), rep.rotation_done_s.end());
  }
  return r;
}

} // namespace pwsim
