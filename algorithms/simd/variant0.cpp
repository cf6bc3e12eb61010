#include "variant0.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <future>
#include <system_error>
#include <thread>

#include "geometry.hpp"
#include "kernel_costs.hpp"
#include "layout_index.hpp"
#include "machine_kernels.hpp"
#include "step_schedule.hpp"

namespace pwsim {

namespace {

constexpr uint32_t kNoVoxel = UINT32_MAX; // padding: no virtual processor at this step

// Each voxel of PE p's block in slot order (x fastest: L.point_of's
// order): f(j, its point under `ss_of_voxel`, or kNoVoxel for padding).
template <class F> void each_slot(const Layout& L, const std::vector<uint32_t>& ss_of_voxel, uint32_t p, F f) {
  const auto b = L.block_of_pe(p);
  uint32_t j = 0;
  for (uint32_t z = b[2] * L.sub[2]; z < (b[2] + 1) * L.sub[2]; ++z)
    for (uint32_t y = b[1] * L.sub[1]; y < (b[1] + 1) * L.sub[1]; ++y)
      for (uint32_t x = b[0] * L.sub[0]; x < (b[0] + 1) * L.sub[0]; ++x)
        f(j++, L.present({x, y, z}) ? ss_of_voxel[linear_index(L.vol, x, y, z)] : kNoVoxel);
}

// VpPlan::visits, in the schedule's order. `used` names the order:
// coloured when asked for and the message graph allows it. Empties
// asg.ss_of_voxel once the visits hold it. For the colouring, the graph's
// sinks come from the assignment, which stays beside the colouring's edges
// and lists (the plan's peak, below the frame's) for the visits.
std::vector<uint32_t> vp_visits(const Layout& L, Assignment& asg, const std::string& schedule,
                                unsigned threads, std::string& used, std::stop_token stop, HostTeam* team) {
  const uint32_t P = L.grid.pe_count(), V = L.voxels_per_pe();
  // Each pass below goes PE by PE, in parts a team may share (above a
  // million voxels a part; each part writes its own PEs').
  const size_t least = std::max<size_t>(1, kHostPartLeast / std::max(V, 1u));
  const auto pe_parts = [&](const std::function<void(uint32_t p0, uint32_t p1)>& part) {
    for_parts(team, P, least,
              [&part](size_t lo, size_t hi) { part(static_cast<uint32_t>(lo), static_cast<uint32_t>(hi)); });
  };
  // The visits in `order` (each PE's slot j to its place order[p * V + j],
  // or slot order), from `ss`, which goes once they hold it (VpPlan).
  const auto visits_of = [&](std::vector<uint32_t>& ss, const std::vector<uint32_t>* order) {
    std::vector<uint32_t> visits(uint64_t{P} * V);
    pe_parts([&](uint32_t p0, uint32_t p1) {
      for (uint32_t p = p0; p < p1; ++p) {
        uint32_t* out = visits.data() + uint64_t{p} * V;
        const uint32_t* to = order ? order->data() + uint64_t{p} * V : nullptr;
        each_slot(L, ss, p, [&](uint32_t j, uint32_t s) { out[to ? to[j] : j] = s; });
      }
    });
    std::vector<uint32_t>().swap(ss);
    return visits;
  };
  used = "natural";
  if (schedule != "coloured" || L.padded()) // padded: blocks of unequal sizes, the message graph is not regular
    return visits_of(asg.ss_of_voxel, nullptr);
  const LayoutIndex idx(L);
  std::vector<uint32_t> sinks(uint64_t{P} * V); // the message of PE k / V's slot k % V goes to PE sinks[k]
  pe_parts([&](uint32_t p0, uint32_t p1) {
    for (uint32_t p = p0; p < p1; ++p) {
      uint32_t* out = sinks.data() + uint64_t{p} * V;
      each_slot(L, asg.ss_of_voxel, p, [&](uint32_t j, uint32_t s) { out[j] = idx.pe_of_point(idx.lattice_point(s)); });
    }
  });
  const auto colour = edge_colour_regular_bipartite(P, P, std::move(sinks), V, threads, stop, team);
  if (stop.stop_requested())
    throw Stopped();
  if (colour.empty())
    return visits_of(asg.ss_of_voxel, nullptr); // V not a power of two: the natural order
  used = "coloured";
  return visits_of(asg.ss_of_voxel, &colour);
}

// One frame of variant 0, one method per phase of the SIMD program.
class Variant0Frame {
public:
  Variant0Frame(Machine& m, const Layout& L, const Classified& c, const Vec3& view_deg, const FrameOptions& opt);
  // The VpPlan: `made` when made for this frame, else its own, made first
  // so that the colouring's lists are gone before the PEs' blocks exist.
  void plan(const VpPlan* made);
  // Classification (and shading), the halo exchange, the memory check.
  void preprocess();
  // Every virtual processor in lock-step: transform, resample, send.
  void rotate();
  // Compositing (with pre-compositing: the segment sends, booked in the
  // rotation, first).
  FrameResult finish();

private:
  struct Vp;
  struct Ahead;
  void vp_step(uint32_t j, Ahead& a);
  uint32_t steps_ahead() const;
  void sample_ahead(Ahead& a, uint32_t j0, uint32_t steps, unsigned threads) const;
  // sample_ahead's work for PEs [lo, hi), their fetches into fetch_pe and fetch_sp.
  struct Fetches {
    std::vector<std::vector<uint32_t>> pe;
    std::vector<std::vector<SamplePoint>> sp;
  };
  void sample_pes(Ahead& a, uint32_t lo, uint32_t hi, Fetches& out) const;
  void keep_pending(std::span<const Vp> vp, std::span<const uint8_t> active);
  void send_samples(std::span<const Vp> vp);

  // A virtual processor at one step: where its sample goes, and the sample.
  struct Vp {
    RouterRequest to{};
    SampleRecord rec{};
    uint8_t exists = 1; // 0: padding, no virtual processor here
  };
  // The samples of the steps [j0, j0 + steps), computed PE by PE ahead of
  // the lock-step (sample_ahead), [(j - j0) * P + p].
  struct Ahead {
    uint32_t j0 = 0, steps = 0;
    std::vector<Vp> vp;
    std::vector<uint8_t> active; // the backward-mapped point is inside the volume
    // per step: the PEs (ascending) whose taps are not all in their block,
    // and their points; the step's corner fetches bring their taps
    Fetches fetch; // .pe[j - j0], .sp[j - j0]
  };

  Machine& m_;
  const Topology& topo_;
  const Layout& L_;
  const Classified& c_;
  const Vec3 view_deg_;
  const FrameOptions& opt_;
  const KernelCosts k_;
  const uint32_t P_, V_;
  const int64_t h_;
  const Filter filter_;
  TapGather gather_; // gather_corners' buffers, reused every step

  FrameResult r_;
  PeBlocks blk_;
  double t_rot_ = 0;
  VpPlan own_plan_;
  const VpPlan* plan_ = nullptr; // own_plan_ or the one given
  Mat3 R_{};
  Vec3 ctr_{};
  TapOffsets offsets_;
  std::array<Ahead, 2> ahead_; // the steps being run, and the next ones being sampled
  std::vector<Voxel2> ss_;                           // PE p's screen-space samples by slot at [p * V, (p + 1) * V)
  std::vector<std::vector<PendingSample>> pending_;  // pre-compositing: per PE, its samples
  std::vector<uint32_t> dst_count_;
  std::vector<RouterRequest> send_req_; // send_samples' buffers, reused every step
  std::vector<SampleRecord> send_rec_;
};

Variant0Frame::Variant0Frame(Machine& m, const Layout& L, const Classified& c, const Vec3& view_deg,
                             const FrameOptions& opt)
    : m_(m), topo_(m.topology()), L_(L), c_(c), view_deg_(view_deg), opt_(opt), k_(KernelCosts::from(m.spec())),
      P_(topo_.pe_count()), V_(L.voxels_per_pe()),
      h_(frame_halo(opt, L)), filter_(opt.filter), dst_count_(P_) {
  r_.halo_used = static_cast<uint32_t>(h_);
}

void Variant0Frame::plan(const VpPlan* made) {
  if (made && made->made_for(L_, view_deg_, opt_.schedule)) {
    plan_ = made;
  } else {
    own_plan_ = plan_vp_order(L_, view_deg_, opt_.schedule, opt_.host_threads);
    plan_ = &own_plan_;
  }
  r_.paired_voxels = plan_->assignment.paired;
  r_.schedule = plan_->schedule;
}

void Variant0Frame::preprocess() {
  m_.set_phase(phase::preprocessing);
  const double t_pre = m_.now_s();
  blk_ = classify_and_exchange(m_, L_, c_, k_, opt_, h_);
  r_.preprocessing_s = m_.now_s() - t_pre;
  const MemoryUse mu =
      frame_memory(L_, h_, c_.byte_valued, (opt_.precomposite ? uint64_t{V_} * 12 : 0) + shading_memory(opt_, L_, h_));
  r_.pe_memory_bytes = mu.total();
  check_memory(m_, mu, std::string("variant ") + (opt_.precomposite ? "precomposite" : "0") + filter_and_halo(opt_, h_));
  if (opt_.classified_read)
    opt_.classified_read(); // the blocks hold all the frame reads of it
}

void Variant0Frame::rotate() {
  m_.set_phase(phase::rotation);
  t_rot_ = m_.now_s();
  build_shading_table(m_, k_, opt_);
  R_ = rotation_matrix(view_deg_);
  ctr_ = volume_centre(L_.vol);
  offsets_ = TapOffsets(blk_, filter_);
  ss_.assign(size_t{P_} * V_, Voxel2{0, 0});
  pending_.resize(opt_.precomposite ? P_ : 0);
  // The steps in runs of steps_ahead(): while one run's steps go, the next
  // run is sampled on a thread of its own (with one host thread, or none to
  // be had, after them). Each run's samples are the same either way.
  const unsigned threads = std::max(1u, opt_.host_threads);
  const uint32_t run = steps_ahead();
  Ahead* now = &ahead_[0];
  Ahead* next = &ahead_[1];
  sample_ahead(*now, 0, std::min(run, V_), threads);
  for (uint32_t j0 = 0; j0 < V_; j0 += now->steps) {
    const uint32_t j1 = j0 + now->steps, steps = std::min(run, V_ - j1);
    std::future<void> sampling;
    if (j1 < V_ && threads > 1) {
      try {
        sampling = std::async(std::launch::async, [this, next, j1, steps, threads] {
          sample_ahead(*next, j1, steps, threads - 1);
        });
      } catch (const std::system_error&) {
      }
    }
    for (uint32_t j = j0; j < j1; ++j) {
      vp_step(j, *now);
      if (opt_.progress)
        opt_.progress(j + 1, V_);
    }
    if (sampling.valid())
      sampling.get(); // rethrows the thread's (out of memory)
    else if (j1 < V_)
      sample_ahead(*next, j1, steps, threads);
    std::swap(now, next);
  }
}

// Steps a run of sample_ahead holds: about an eighth of the steps, so that
// the first run (sampled before any step can go) is short, and at most
// 2^21 samples, so that the two runs in memory hold at most the 2^22
// (about 100 MB of records) one run held before the pipelining.
uint32_t Variant0Frame::steps_ahead() const {
  constexpr uint64_t samples_ahead = uint64_t{1} << 21;
  return static_cast<uint32_t>(std::clamp<uint64_t>(std::min<uint64_t>(samples_ahead / P_, (V_ + 7) / 8), 1, V_));
}

void Variant0Frame::vp_step(uint32_t j, Ahead& a) {
  const size_t at = size_t(j - a.j0) * P_;
  const std::span<Vp> vp(a.vp.data() + at, P_);
  const std::span<const uint8_t> active(a.active.data() + at, P_);
  const auto& fetch_pe = a.fetch.pe[j - a.j0];
  const auto& fetch_sp = a.fetch.sp[j - a.j0];
  m_.compute_all(k_.vp_loop_iteration + k_.transform, {}, "transform");
  const TapBlock& taps = gather_corners(m_, L_, blk_, fetch_sp, fetch_pe, filter_, &r_.remote_fetches, gather_);
  m_.compute_all(sample_cycles(k_, opt_), active, "resample");
  for (size_t k = 0; k < fetch_pe.size(); ++k) {
    const Voxel2 v = interpolate(fetch_sp[k], taps.of(k), filter_);
    vp[fetch_pe[k]].rec.opacity = v.a;
    vp[fetch_pe[k]].rec.intensity = v.i;
  }
  if (opt_.precomposite)
    keep_pending(vp, active);
  else
    send_samples(vp);
}

// The host's work for the steps [j0, j0 + steps) into `a`, PE by PE, so
// that a PE's block stays in cache over its run (the lock-step order would
// visit every block once a step): each virtual processor's voxel, where its
// sample goes, its backward-mapped point and, where its taps are all in
// its block, its sample. It reads only what no step changes (the plan, the
// blocks), so it may run beside the steps of another run. The machine's
// operations stay in the steps, in their order. With host threads to
// spare, each takes a range of PEs; their fetch lists are joined in PE
// order, as one thread makes them.
void Variant0Frame::sample_ahead(Ahead& a, uint32_t j0, uint32_t steps, unsigned host_threads) const {
  constexpr uint32_t pes_a_thread = 512; // below this a thread costs more than it saves
  a.j0 = j0;
  a.steps = steps;
  a.vp.assign(size_t(steps) * P_, Vp{});
  a.active.assign(size_t(steps) * P_, 0);
  const auto threads = std::clamp<uint32_t>(P_ / pes_a_thread, 1, host_threads);
  std::vector<Fetches> parts(threads - 1);
  std::vector<std::exception_ptr> failed(threads - 1);
  std::vector<std::jthread> helpers;
  const auto lo = [&](uint32_t t) { return static_cast<uint32_t>(uint64_t{P_} * t / threads); };
  for (uint32_t t = 1; t < threads; ++t) {
    try {
      helpers.emplace_back([this, &a, &parts, &failed, t, from = lo(t), to = lo(t + 1)] {
        try {
          sample_pes(a, from, to, parts[t - 1]);
        } catch (...) {
          failed[t - 1] = std::current_exception();
        }
      });
    } catch (const std::system_error&) { // no thread to be had: this one does the range
      sample_pes(a, lo(t), lo(t + 1), parts[t - 1]);
    }
  }
  sample_pes(a, 0, lo(1), a.fetch);
  helpers.clear(); // joins
  for (const std::exception_ptr& e : failed)
    if (e)
      std::rethrow_exception(e); // a helper's (out of memory): the frame's, as on one thread
  for (const Fetches& part : parts)
    for (uint32_t i = 0; i < steps; ++i) {
      a.fetch.pe[i].insert(a.fetch.pe[i].end(), part.pe[i].begin(), part.pe[i].end());
      a.fetch.sp[i].insert(a.fetch.sp[i].end(), part.sp[i].begin(), part.sp[i].end());
    }
}

void Variant0Frame::sample_pes(Ahead& a, uint32_t lo, uint32_t hi, Fetches& out) const {
  out.pe.resize(a.steps);
  out.sp.resize(a.steps);
  for (uint32_t i = 0; i < a.steps; ++i) {
    out.pe[i].clear();
    out.sp[i].clear();
  }
  std::array<Voxel2, max_taps> taps{};
  const LayoutIndex idx(L_);
  for (uint32_t p = lo; p < hi; ++p)
    for (uint32_t i = 0; i < a.steps; ++i) {
      const uint32_t s = plan_->visits[uint64_t{p} * V_ + a.j0 + i];
      Vp& vp = a.vp[size_t(i) * P_ + p];
      if (s == kNoVoxel) {
        vp.exists = 0;
        continue;
      }
      const auto q = idx.lattice_point(s); // found once for the target and the sample point
      vp.to = {p, idx.pe_of_point(q)};
      vp.rec = {0, 0, idx.slot_of_point(q)};
      const SamplePoint sp = destination_sample_point(L_, R_, ctr_, q, filter_);
      a.active[size_t(i) * P_ + p] = sp.inside;
      if (!sp.inside)
        continue; // zero by geometry
      if (!offsets_.read_local(L_, blk_[p], sp, taps.data())) {
        out.pe[i].push_back(p);
        out.sp[i].push_back(sp);
        continue;
      }
      const Voxel2 v = interpolate(sp, taps, filter_);
      vp.rec.opacity = v.a;
      vp.rec.intensity = v.i;
    }
}

// A sample whose backward-mapped point is outside the volume is zero by
// geometry (the rotated cube's corners): it joins no segment.
void Variant0Frame::keep_pending(std::span<const Vp> vp, std::span<const uint8_t> active) {
  for (uint32_t p = 0; p < P_; ++p) {
    if (vp[p].exists && active[p])
      pending_[p].push_back({vp[p].to.dst_pe, vp[p].rec.slot, {vp[p].rec.opacity, vp[p].rec.intensity}});
    else
      ++r_.precomposite_geometric_zeros;
  }
}

// Every virtual processor sends its sample (n^3 sends per PE), zero or not.
void Variant0Frame::send_samples(std::span<const Vp> vp) {
  std::vector<RouterRequest>& req = send_req_;
  std::vector<SampleRecord>& rec = send_rec_;
  req.clear();
  rec.clear();
  for (uint32_t p = 0; p < P_; ++p)
    if (vp[p].exists) {
      req.push_back(vp[p].to);
      rec.push_back(vp[p].rec);
    }
  const OpCounters sc = m_.router_send_data(req, bytes_of(rec), sizeof(SampleRecord), sample_wire_bytes, "sample_send");
  r_.sample_sends.messages += sc.messages;
  r_.sample_sends.bytes += sc.bytes;
  r_.sample_sends.passes += sc.passes;
  r_.collisions_per_step.push_back(sc.collisions);
  r_.ideal_send_passes += sc.conflict_free_passes; // the machine's, from its schedule
  std::fill(dst_count_.begin(), dst_count_.end(), 0u);
  for (size_t k = 0; k < req.size(); ++k) {
    r_.step_destination_conflicts += dst_count_[req[k].dst_pe]++ > 0;
    ss_[size_t{req[k].dst_pe} * V_ + rec[k].slot] = {rec[k].opacity, rec[k].intensity};
  }
}

FrameResult Variant0Frame::finish() {
  if (opt_.precomposite) {
    // The segments are the rotation's sends; the merge at the receivers and
    // the tree are compositing (the paper's split: sends in rotation).
    auto col = precomposite_and_send(m_, L_, pending_, &r_.precomposite, opt_.early_termination);
    r_.precomposited = true;
    r_.rotation_s = m_.now_s() - t_rot_ - r_.precomposite.merge_s;
    m_.set_phase(phase::compositing);
    const double t_comp = m_.now_s();
    r_.image = composite_tree(m_, L_, col, opt_.early_termination);
    r_.compositing_s = m_.now_s() - t_comp + r_.precomposite.merge_s;
    return std::move(r_);
  }
  r_.rotation_s = m_.now_s() - t_rot_;
  r_.congestion =
      r_.ideal_send_passes > 0 ? double(r_.sample_sends.passes) / double(r_.ideal_send_passes) - 1.0 : 0.0;
  m_.set_phase(phase::compositing);
  const double t_comp = m_.now_s();
  r_.image = composite_frame(m_, L_, ss_, opt_.early_termination);
  r_.compositing_s = m_.now_s() - t_comp;
  return std::move(r_);
}

} // namespace

bool VpPlan::made_for(const Layout& L, const Vec3& view, const std::string& schedule_option) const {
  const Layout& M = layout;
  return M.vol == L.vol && M.blocks == L.blocks && M.sub == L.sub && M.tiles_x == L.tiles_x &&
         M.tiles_y == L.tiles_y && M.grid.rows == L.grid.rows && M.grid.cols == L.grid.cols && view_deg == view &&
         schedule_asked == schedule_option;
}

VpPlan plan_vp_order(const Layout& L, const Vec3& view_deg, const std::string& schedule, unsigned threads,
                     std::stop_token stop, HostTeam* team) {
  VpPlan p{L, view_deg, schedule, make_assignment(L.vol, view_deg, false, team), {}, {}};
  if (stop.stop_requested())
    throw Stopped();
  p.visits = vp_visits(L, p.assignment, schedule, threads, p.schedule, std::move(stop), team);
  return p;
}

FrameResult render_variant0(Machine& m, const Layout& L, const Classified& c, const Vec3& view_deg,
                            const FrameOptions& opt, const VpPlan* plan) {
  Variant0Frame f(m, L, c, view_deg, opt);
  f.plan(plan);
  f.preprocess(); // reported apart
  f.rotate();
  return f.finish();
}

} // namespace pwsim
