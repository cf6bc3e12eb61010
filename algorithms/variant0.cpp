#include "variant0.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "errors.hpp"
#include "geometry.hpp"
#include "step_schedule.hpp"

namespace pwsim {

namespace {

struct SampleRecord {
  float intensity;
  float opacity;
  uint32_t slot;
};
constexpr uint32_t sample_wire_bytes = 10; // two float32 and a 16-bit slot

struct Voxel2 {
  float a, i;
};

// A PE's classified block with its halo: (n + 2h)^3 voxels.
struct LocalBlock {
  std::array<int64_t, 3> origin; // global coordinates of local (0,0,0)
  std::array<int64_t, 3> ext;    // n + 2h
  int64_t h;
  std::vector<Voxel2> v;
  bool contains(int64_t x, int64_t y, int64_t z) const {
    return x >= origin[0] - h && x < origin[0] - h + ext[0] && y >= origin[1] - h && y < origin[1] - h + ext[1] &&
           z >= origin[2] - h && z < origin[2] - h + ext[2];
  }
  Voxel2& at(int64_t x, int64_t y, int64_t z) {
    const int64_t lx = x - origin[0] + h, ly = y - origin[1] + h, lz = z - origin[2] + h;
    return v[static_cast<size_t>((lz * ext[1] + ly) * ext[0] + lx)];
  }
};

template <class T> std::span<std::byte> bytes_of(std::vector<T>& v) {
  return {reinterpret_cast<std::byte*>(v.data()), v.size() * sizeof(T)};
}

// The global voxel boxes a PE sends in one halo phase: the h-thick slab of
// its extended block next to the face `sign` along `axis`, restricted to
// the coordinates already filled (axes before `axis` include their halo).
struct Box {
  std::array<int64_t, 3> lo, hi; // [lo, hi)
  uint64_t count() const { return uint64_t(hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]); }
};

Box send_box(const LocalBlock& b, const Layout& L, int axis, int sign) {
  Box box;
  for (int i = 0; i < 3; ++i) {
    const int64_t n = L.sub[i];
    if (i < axis) { // already has its halo
      box.lo[i] = b.origin[i] - b.h;
      box.hi[i] = b.origin[i] + n + b.h;
    } else {
      box.lo[i] = b.origin[i];
      box.hi[i] = b.origin[i] + n;
    }
  }
  if (sign > 0)
    box.lo[axis] = box.hi[axis] - b.h; // my top slab goes to the + neighbour
  else
    box.hi[axis] = box.lo[axis] + b.h; // my bottom slab goes to the - neighbour
  return box;
}

} // namespace

FrameResult render_variant0(Machine& m, const Layout& L, const Classified& c, const Vec3& view_deg,
                            const FrameOptions& opt) {
  const Topology& topo = m.topology();
  const uint32_t P = topo.pe_count();
  const uint32_t V = L.voxels_per_pe();
  const auto& spec = m.spec();
  const auto cyc = [&](const char* name) { return static_cast<uint64_t>(std::llround(spec.real(name))); };
  FrameResult r;
  const int64_t h = std::min<int64_t>(opt.halo, std::min({L.sub[0], L.sub[1], L.sub[2]}));
  r.halo_used = static_cast<uint32_t>(h);
  const int64_t N[3] = {L.vol[0], L.vol[1], L.vol[2]};

  // ---- Pre-processing: classification (the fields are given), shading
  // cost, and the halo exchange through the networks.
  const double t_pre = m.now_s();
  m.compute_all(cyc("cycles_classify") * V, {}, "classify");
  if (opt.shading)
    m.compute_all(cyc("cycles_shade") * V * std::max<uint32_t>(1, opt.lights), {}, "shade");

  std::vector<LocalBlock> blk(P);
  for (uint32_t p = 0; p < P; ++p) {
    const auto b = L.block_of_pe(p);
    auto& lb = blk[p];
    lb.origin = {int64_t(b[0]) * L.sub[0], int64_t(b[1]) * L.sub[1], int64_t(b[2]) * L.sub[2]};
    lb.h = h;
    lb.ext = {L.sub[0] + 2 * h, L.sub[1] + 2 * h, L.sub[2] + 2 * h};
    lb.v.assign(static_cast<size_t>(lb.ext[0] * lb.ext[1] * lb.ext[2]), Voxel2{0, 0});
    for (uint32_t s = 0; s < V; ++s) {
      const auto q = L.point_of(p, s);
      const uint64_t gi = linear_index(c.dims, q[0], q[1], q[2]);
      lb.at(q[0], q[1], q[2]) = {c.opacity[gi], c.intensity[gi]};
    }
  }
  for (int axis = 0; axis < 3; ++axis)
    for (int sign : {+1, -1}) {
      // Every PE with a neighbour block on that side sends its slab.
      std::vector<uint8_t> active(P, 0);
      std::vector<RouterRequest> req;
      std::vector<uint32_t> senders;
      for (uint32_t p = 0; p < P; ++p) {
        auto b = L.block_of_pe(p);
        const int64_t nb = int64_t(b[axis]) + sign;
        if (nb < 0 || nb >= L.blocks[axis])
          continue;
        b[axis] = static_cast<uint32_t>(nb);
        active[p] = 1;
        senders.push_back(p);
        req.push_back({p, L.pe_of_block(b[0], b[1], b[2])});
      }
      const Box shape = send_box(blk[0], L, axis, sign);
      const uint64_t count = shape.count();
      std::vector<Voxel2> records(senders.size() * count);
      for (size_t k = 0; k < senders.size(); ++k) {
        auto& lb = blk[senders[k]];
        const Box box = send_box(lb, L, axis, sign);
        size_t o = k * count;
        for (int64_t z = box.lo[2]; z < box.hi[2]; ++z)
          for (int64_t y = box.lo[1]; y < box.hi[1]; ++y)
            for (int64_t x = box.lo[0]; x < box.hi[0]; ++x)
              records[o++] = lb.at(x, y, z);
      }
      const auto bytes = static_cast<uint32_t>(count * sizeof(Voxel2));
      const std::string label = std::string("halo_") + "xyz"[axis] + (sign > 0 ? "+" : "-");
      if (axis < 2) {
        const Dir d = axis == 0 ? (sign > 0 ? Dir::E : Dir::W) : (sign > 0 ? Dir::S : Dir::N);
        m.xnet_shift_data(d, 1, active, bytes_of(records), bytes, bytes, label);
      } else {
        m.router_send_data(req, bytes_of(records), bytes, bytes, label);
      }
      for (size_t k = 0; k < senders.size(); ++k) {
        const Box box = send_box(blk[senders[k]], L, axis, sign);
        auto& dst = blk[req[k].dst_pe];
        size_t o = k * count;
        for (int64_t z = box.lo[2]; z < box.hi[2]; ++z)
          for (int64_t y = box.lo[1]; y < box.hi[1]; ++y)
            for (int64_t x = box.lo[0]; x < box.hi[0]; ++x)
              dst.at(x, y, z) = records[o++];
      }
    }
  r.preprocessing_s = m.now_s() - t_pre;
  r.pe_memory_bytes = blk[0].v.size() * sizeof(Voxel2) + uint64_t{V} * (sizeof(SampleRecord) + 4) +
                      uint64_t{L.sub[0]} * L.sub[1] * 8;
  if (r.pe_memory_bytes > static_cast<uint64_t>(spec.integer("pe_memory_bytes")))
    throw InputError("variant 0 needs " + std::to_string(r.pe_memory_bytes) + " bytes per PE (block with halo " +
                     std::to_string(h) + ", samples, columns) but " + spec.file() + " gives pe_memory_bytes = " +
                     std::to_string(spec.integer("pe_memory_bytes")) + "; use a smaller [render] halo or volume");

  // ---- Rotation: transform, resample, send.
  const double t_rot = m.now_s();
  const Assignment asg = make_assignment(L.vol, view_deg);
  r.paired_voxels = asg.paired;
  const Mat3 R = rotation_matrix(view_deg);
  const Vec3 ctr = volume_centre(L.vol);
  const bool nearest = opt.filter == "nearest";
  std::vector<std::vector<SampleRecord>> ss(P, std::vector<SampleRecord>(V, SampleRecord{0, 0, 0}));
  const uint64_t cyc_step = cyc("cycles_vp_loop_iteration") + cyc("cycles_transform");
  const uint64_t cyc_sample = nearest ? cyc("cycles_nearest_sample") : cyc("cycles_trilinear_sample");

  struct Need {
    bool inside = false;
    std::array<int64_t, 3> base{};
    std::array<double, 3> frac{};
    std::array<Voxel2, 8> corner{};
  };
  // The order each PE visits its VPs in.
  std::vector<uint32_t> vp_order(uint64_t{P} * V);
  for (uint32_t p = 0; p < P; ++p)
    for (uint32_t j = 0; j < V; ++j)
      vp_order[uint64_t{p} * V + j] = j;
  r.schedule = "natural";
  if (opt.schedule == "coloured") {
    std::vector<std::pair<uint32_t, uint32_t>> edges(uint64_t{P} * V);
    for (uint32_t p = 0; p < P; ++p)
      for (uint32_t j = 0; j < V; ++j) {
        const auto q = L.point_of(p, j);
        const uint32_t s = asg.ss_of_voxel[linear_index(L.vol, q[0], q[1], q[2])];
        edges[uint64_t{p} * V + j] = {p, L.pe_of_point(s % L.vol[0], (s / L.vol[0]) % L.vol[1], s / (L.vol[0] * L.vol[1]))};
      }
    const auto colour = edge_colour_regular_bipartite(P, P, edges, V);
    if (!colour.empty()) {
      for (uint32_t p = 0; p < P; ++p)
        for (uint32_t j = 0; j < V; ++j)
          vp_order[uint64_t{p} * V + colour[uint64_t{p} * V + j]] = j;
      r.schedule = "coloured";
    }
  }
  std::vector<Need> need(P);
  std::vector<uint32_t> dst_count(P);
  std::vector<RouterRequest> send_req(P);
  std::vector<SampleRecord> send_rec(P);
  std::vector<uint32_t> out_ch(topo.channel_count()), in_ch(topo.channel_count());
  for (uint32_t j = 0; j < V; ++j) {
    m.compute_all(cyc_step, {}, "transform");
    std::vector<uint8_t> active(P, 0);
    // Which corners each PE needs from beyond its halo.
    std::array<std::vector<RouterRequest>, 8> fetch_req;
    std::array<std::vector<uint32_t>, 8> fetch_pe;
    std::array<std::vector<std::array<int64_t, 3>>, 8> fetch_at;
    for (uint32_t p = 0; p < P; ++p) {
      const auto q = L.point_of(p, vp_order[uint64_t{p} * V + j]);
      const uint32_t s = asg.ss_of_voxel[linear_index(L.vol, q[0], q[1], q[2])];
      const uint32_t sx = s % L.vol[0], sy = (s / L.vol[0]) % L.vol[1], sz = s / (L.vol[0] * L.vol[1]);
      const Vec3 pp = backward_map(R, ctr, {double(sx), double(sy), double(sz)});
      send_req[p] = {p, L.pe_of_point(sx, sy, sz)};
      send_rec[p] = {0, 0, L.slot_of_point(sx, sy, sz)};
      Need& nd = need[p];
      nd.inside = !(pp[0] < 0 || pp[1] < 0 || pp[2] < 0 || pp[0] > N[0] - 1 || pp[1] > N[1] - 1 || pp[2] > N[2] - 1);
      if (!nd.inside)
        continue;
      active[p] = 1;
      const int corners = nearest ? 1 : 8;
      for (int i = 0; i < 3; ++i) {
        if (nearest) {
          nd.base[i] = static_cast<int64_t>(std::floor(pp[i] + 0.5));
          nd.frac[i] = 0;
        } else {
          const double f = std::floor(pp[i]);
          nd.base[i] = static_cast<int64_t>(f);
          nd.frac[i] = pp[i] - f;
        }
      }
      for (int k = 0; k < corners; ++k) {
        const int64_t x = nd.base[0] + (k & 1), y = nd.base[1] + ((k >> 1) & 1), z = nd.base[2] + ((k >> 2) & 1);
        if (x >= N[0] || y >= N[1] || z >= N[2]) { // beyond the far face: weight 0
          nd.corner[k] = {0, 0};
        } else if (blk[p].contains(x, y, z)) {
          nd.corner[k] = blk[p].at(x, y, z);
        } else {
          const uint32_t owner = L.pe_of_point(uint32_t(x), uint32_t(y), uint32_t(z));
          fetch_req[k].push_back({p, owner});
          fetch_pe[k].push_back(p);
          fetch_at[k].push_back({x, y, z});
        }
      }
    }
    for (int k = 0; k < 8; ++k) {
      if (fetch_req[k].empty())
        continue;
      std::vector<Voxel2> rec(fetch_req[k].size());
      for (size_t i = 0; i < rec.size(); ++i) {
        const auto& g = fetch_at[k][i];
        rec[i] = blk[fetch_req[k][i].dst_pe].at(g[0], g[1], g[2]); // the owner's own voxel
      }
      m.router_fetch_data(fetch_req[k], bytes_of(rec), sizeof(Voxel2), sizeof(Voxel2), "neighbour_fetch");
      for (size_t i = 0; i < rec.size(); ++i)
        need[fetch_pe[k][i]].corner[k] = rec[i];
      r.remote_fetches += rec.size();
    }
    m.compute_all(cyc_sample, active, "resample");
    for (uint32_t p = 0; p < P; ++p) {
      const Need& nd = need[p];
      if (!nd.inside)
        continue;
      if (nearest) {
        send_rec[p].opacity = nd.corner[0].a;
        send_rec[p].intensity = nd.corner[0].i;
        continue;
      }
      double a = 0, i = 0;
      for (int k = 0; k < 8; ++k) {
        const double w = ((k & 1) ? nd.frac[0] : 1 - nd.frac[0]) * (((k >> 1) & 1) ? nd.frac[1] : 1 - nd.frac[1]) *
                         (((k >> 2) & 1) ? nd.frac[2] : 1 - nd.frac[2]);
        a += w * nd.corner[k].a;
        i += w * nd.corner[k].i;
      }
      send_rec[p].opacity = static_cast<float>(a);
      send_rec[p].intensity = static_cast<float>(i);
    }
    // Every virtual processor sends its sample (the base algorithm's n^3
    // sends per PE), zero or not.
    RouterSchedule sched;
    const OpCounters sc =
        m.router_send_data(send_req, bytes_of(send_rec), sizeof(SampleRecord), sample_wire_bytes, "sample_send", &sched);
    r.sample_sends.add(sc);
    r.collisions_per_step.push_back(sc.collisions);
    std::fill(dst_count.begin(), dst_count.end(), 0u);
    for (const auto& rq : send_req)
      r.step_destination_conflicts += dst_count[rq.dst_pe]++ > 0;
    std::fill(out_ch.begin(), out_ch.end(), 0u);
    std::fill(in_ch.begin(), in_ch.end(), 0u);
    for (const auto& rq : send_req) {
      ++out_ch[topo.cluster_of(rq.src_pe)];
      ++in_ch[topo.cluster_of(rq.dst_pe)];
    }
    r.ideal_send_passes += std::max(*std::max_element(out_ch.begin(), out_ch.end()),
                                    *std::max_element(in_ch.begin(), in_ch.end()));
    for (uint32_t p = 0; p < P; ++p) {
      const auto& rec = send_rec[p];
      ss[send_req[p].dst_pe][rec.slot] = rec;
    }
  }
  r.rotation_s = m.now_s() - t_rot;
  r.congestion = r.ideal_send_passes > 0 ? double(r.sample_sends.passes) / double(r.ideal_send_passes) - 1.0 : 0.0;

  // ---- Compositing: local columns, then a binary tree over z-blocks.
  const double t_comp = m.now_s();
  const uint32_t cols = L.sub[0] * L.sub[1];
  struct CA {
    float c, a;
  };
  std::vector<std::vector<CA>> col(P, std::vector<CA>(cols, CA{0, 0}));
  m.compute_all(cyc("cycles_composite") * V, {}, "composite_local");
  for (uint32_t p = 0; p < P; ++p)
    for (uint32_t k = 0; k < cols; ++k) {
      float C = 0, A = 0;
      for (uint32_t z = 0; z < L.sub[2]; ++z) {
        const auto& smp = ss[p][z * cols + k];
        C += (1 - A) * smp.opacity * smp.intensity;
        A += (1 - A) * smp.opacity;
      }
      col[p][k] = {C, A};
    }
  for (uint32_t span = 1; span < L.blocks[2]; span *= 2) {
    std::vector<RouterRequest> req;
    std::vector<CA> rec;
    std::vector<uint8_t> receivers(P, 0);
    for (uint32_t p = 0; p < P; ++p) {
      const auto b = L.block_of_pe(p);
      if (b[2] % (2 * span) != span)
        continue;
      const uint32_t front = L.pe_of_block(b[0], b[1], b[2] - span);
      req.push_back({p, front});
      receivers[front] = 1;
      rec.insert(rec.end(), col[p].begin(), col[p].end());
    }
    const auto bytes = static_cast<uint32_t>(cols * sizeof(CA));
    m.router_send_data(req, bytes_of(rec), bytes, bytes, "composite_tree");
    m.compute_all(cyc("cycles_composite") * cols, receivers, "composite_tree");
    for (size_t k = 0; k < req.size(); ++k) {
      auto& front = col[req[k].dst_pe];
      for (uint32_t i = 0; i < cols; ++i) {
        const CA back = rec[k * cols + i];
        front[i].c += (1 - front[i].a) * back.c;
        front[i].a += (1 - front[i].a) * back.a;
      }
    }
  }
  r.compositing_s = m.now_s() - t_comp;

  r.image = Image(L.vol[0], L.vol[1]);
  for (uint32_t by = 0; by < L.blocks[1]; ++by)
    for (uint32_t bx = 0; bx < L.blocks[0]; ++bx) {
      const uint32_t p = L.pe_of_block(bx, by, 0);
      for (uint32_t k = 0; k < cols; ++k)
        r.image.set(bx * L.sub[0] + k % L.sub[0], by * L.sub[1] + k / L.sub[0], col[p][k].c, col[p][k].a);
    }
  return r;
}

} // namespace pwsim
