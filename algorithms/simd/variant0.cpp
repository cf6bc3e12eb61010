#include "variant0.hpp"

#include <algorithm>
#include <cmath>

#include "errors.hpp"
#include "geometry.hpp"
#include "machine_kernels.hpp"
#include "step_schedule.hpp"

namespace pwsim {

namespace {

uint32_t pe_of_lattice_index(const Layout& L, uint32_t s) {
  return L.pe_of_point(s % L.vol[0], (s / L.vol[0]) % L.vol[1], s / (L.vol[0] * L.vol[1]));
}

// vp_order[p * V + step] = the slot PE p visits at that step.
std::vector<uint32_t> vp_order(const Layout& L, const Assignment& asg, const std::string& schedule,
                               std::string& used) {
  const uint32_t P = L.grid.pe_count(), V = L.voxels_per_pe();
  std::vector<uint32_t> order(uint64_t{P} * V);
  for (uint32_t p = 0; p < P; ++p)
    for (uint32_t j = 0; j < V; ++j)
      order[uint64_t{p} * V + j] = j;
  used = "natural";
  if (schedule != "coloured")
    return order;
  if (L.padded())
    return order; // blocks of unequal sizes: the message graph is not regular
  std::vector<std::pair<uint32_t, uint32_t>> edges(uint64_t{P} * V);
  for (uint32_t p = 0; p < P; ++p)
    for (uint32_t j = 0; j < V; ++j) {
      const auto q = L.point_of(p, j);
      edges[uint64_t{p} * V + j] = {p, pe_of_lattice_index(L, asg.ss_of_voxel[linear_index(L.vol, q[0], q[1], q[2])])};
    }
  const auto colour = edge_colour_regular_bipartite(P, P, edges, V);
  if (colour.empty())
    return order; // V not a power of two: the natural order
  for (uint32_t p = 0; p < P; ++p)
    for (uint32_t j = 0; j < V; ++j)
      order[uint64_t{p} * V + colour[uint64_t{p} * V + j]] = j;
  used = "coloured";
  return order;
}

} // namespace

FrameResult render_variant0(Machine& m, const Layout& L, const Classified& c, const Vec3& view_deg,
                            const FrameOptions& opt) {
  const Topology& topo = m.topology();
  const uint32_t P = topo.pe_count();
  const uint32_t V = L.voxels_per_pe();
  FrameResult r;
  const int64_t h = std::min<int64_t>(opt.halo, std::min({L.sub[0], L.sub[1], L.sub[2]}));
  r.halo_used = static_cast<uint32_t>(h);

  // ---- Pre-processing.
  const double t_pre = m.now_s();
  m.compute_all(cycles_of(m, "cycles_classify") * V, {}, "classify");
  if (opt.shading)
    m.compute_all(cycles_of(m, "cycles_shade") * V * std::max<uint32_t>(1, opt.lights), {}, "shade");
  std::vector<LocalBlock> blk = exchange_halo(m, L, c, h);
  r.preprocessing_s = m.now_s() - t_pre;
  {
    const MemoryUse mu = frame_memory(L, h, c.byte_valued, opt.precomposite ? uint64_t{V} * 12 : 0);
    r.pe_memory_bytes = mu.total();
    check_memory(m, mu, std::string("variant ") + (opt.precomposite ? "precomposite" : "0"));
  }

  // ---- Rotation: transform, resample, send.
  const double t_rot = m.now_s();
  const Assignment asg = make_assignment(L.vol, view_deg);
  r.paired_voxels = asg.paired;
  const std::vector<uint32_t> order = vp_order(L, asg, opt.schedule, r.schedule);
  const Mat3 R = rotation_matrix(view_deg);
  const Vec3 ctr = volume_centre(L.vol);
  const bool nearest = opt.filter == "nearest";
  std::vector<std::vector<SampleRecord>> ss(P, std::vector<SampleRecord>(V, SampleRecord{0, 0, 0}));
  const uint64_t cyc_step = cycles_of(m, "cycles_vp_loop_iteration") + cycles_of(m, "cycles_transform");
  const uint64_t cyc_sample = cycles_of(m, nearest ? "cycles_nearest_sample" : "cycles_trilinear_sample");

  std::vector<SamplePoint> sp(P);
  std::vector<RouterRequest> send_req(P);
  std::vector<SampleRecord> send_rec(P);
  std::vector<uint32_t> dst_count(P);
  std::vector<uint8_t> active(P), exists(P, 1);
  std::vector<std::vector<PendingSample>> pending(opt.precomposite ? P : 0);
  std::vector<RouterRequest> step_req;
  std::vector<SampleRecord> step_rec;
  for (uint32_t j = 0; j < V; ++j) {
    m.compute_all(cyc_step, {}, "transform");
    for (uint32_t p = 0; p < P; ++p) {
      const auto q = L.point_of(p, order[uint64_t{p} * V + j]);
      exists[p] = L.present(q);
      if (!exists[p]) { // padding: no virtual processor here
        sp[p] = SamplePoint{};
        active[p] = 0;
        continue;
      }
      const uint32_t s = asg.ss_of_voxel[linear_index(L.vol, q[0], q[1], q[2])];
      const uint32_t sx = s % L.vol[0], sy = (s / L.vol[0]) % L.vol[1], sz = s / (L.vol[0] * L.vol[1]);
      send_req[p] = {p, L.pe_of_point(sx, sy, sz)};
      send_rec[p] = {0, 0, L.slot_of_point(sx, sy, sz)};
      sp[p] = sample_point(L, backward_map(R, ctr, {double(sx), double(sy), double(sz)}), nearest);
      active[p] = sp[p].inside;
    }
    const auto corners = gather_corners(m, L, blk, sp, nearest, &r.remote_fetches);
    m.compute_all(cyc_sample, active, "resample");
    for (uint32_t p = 0; p < P; ++p) {
      const Voxel2 v = interpolate(sp[p], corners[p], nearest);
      send_rec[p].opacity = v.a;
      send_rec[p].intensity = v.i;
    }
    if (opt.precomposite) {
      // A sample whose backward-mapped point is outside the volume is zero
      // by geometry (the rotated cube's corners): it joins no segment.
      for (uint32_t p = 0; p < P; ++p)
        if (exists[p] && sp[p].inside)
          pending[p].push_back({send_req[p].dst_pe, send_rec[p].slot, {send_rec[p].opacity, send_rec[p].intensity}});
        else
          ++r.precomposite_geometric_zeros;
      continue;
    }
    // Every virtual processor sends its sample (n^3 sends per PE), zero or not.
    step_req.clear();
    step_rec.clear();
    for (uint32_t p = 0; p < P; ++p)
      if (exists[p]) {
        step_req.push_back(send_req[p]);
        step_rec.push_back(send_rec[p]);
      }
    const OpCounters sc =
        m.router_send_data(step_req, bytes_of(step_rec), sizeof(SampleRecord), sample_wire_bytes, "sample_send");
    r.sample_sends.messages += sc.messages;
    r.sample_sends.bytes += sc.bytes;
    r.sample_sends.passes += sc.passes;
    r.collisions_per_step.push_back(sc.collisions);
    r.ideal_send_passes += conflict_free_passes(topo, step_req);
    std::fill(dst_count.begin(), dst_count.end(), 0u);
    for (size_t k = 0; k < step_req.size(); ++k) {
      r.step_destination_conflicts += dst_count[step_req[k].dst_pe]++ > 0;
      ss[step_req[k].dst_pe][step_rec[k].slot] = step_rec[k];
    }
  }
  if (opt.precomposite) {
    // The segments are the rotation's sends; the merge at the receivers and
    // the tree are compositing (the paper's split: sends in rotation).
    auto col = precomposite_and_send(m, L, pending, &r.precomposite, opt.early_termination);
    r.precomposited = true;
    r.rotation_s = m.now_s() - t_rot - r.precomposite.merge_s;
    const double t_comp = m.now_s();
    r.image = composite_tree(m, L, col, opt.early_termination);
    r.compositing_s = m.now_s() - t_comp + r.precomposite.merge_s;
    return r;
  }
  r.rotation_s = m.now_s() - t_rot;
  r.congestion = r.ideal_send_passes > 0 ? double(r.sample_sends.passes) / double(r.ideal_send_passes) - 1.0 : 0.0;

  // ---- Compositing.
  const double t_comp = m.now_s();
  r.image = composite_frame(m, L, ss, opt.early_termination);
  r.compositing_s = m.now_s() - t_comp;
  return r;
}

} // namespace pwsim
