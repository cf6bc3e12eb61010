#include "render.hpp"

#include <chrono>
#include <optional>
#include <stdexcept>
#include <system_error>

#include "admission.hpp"
#include "errors.hpp"
#include "family.hpp"
#include "kernel_costs.hpp"
#include "machine_kernels.hpp"
#include "report.hpp"
#include "step_schedule.hpp"
#include "volume_io.hpp"

namespace pwsim {

Volume load_scene_volume(const Scene& s) {
  if (is_builtin_volume(s.volume_source))
    return make_builtin_volume(s.volume_source);
  return load_volume_file(s.volume_source, s.raw);
}

namespace {

PlatformFacts platform_facts(Simulation& sim, const MachineFamily& family) {
  const PlatformSpec& s = sim.spec();
  PlatformFacts p;
  p.file = s.file();
  p.pes = s.params().pe_count;
  p.machine = s.params().machine;
  p.mimd = sim.mimd();
  p.pe_memory_bytes = s.params().pe_memory_bytes;
  family.describe(sim, p);
  p.props = s.props();
  p.simgrid_config = s.simgrid_config();
  p.machine_changes = s.machine_changes();
  return p;
}

// What the layout and the family refuse of the variant: the checks made
// before the volume is read (admission.hpp), made again for a run whose
// volume came another way.
void refuse_what_cannot_run(const VariantInfo& v, const Layout& L, const MachineFamily& family) {
  refuse_before_the_read(v, L, family);
}

void check_image(const Classified& cls, RunResult& r) {
  ImageCheck ic;
  r.reference = raycast(cls, r.scene.view_deg, filter_name(r.scene.render.filter), &ic.raycaster,
                        r.scene.render.early_termination);
  ic.vs_reference = compare_images(r.image, r.reference);
  r.check = ic;
}

} // namespace

// The frame's options: the scene's settings with the variant's fixed ones
// (VariantInfo::fixes) applied.
FrameOptions frame_options(const Scene& sc, const VariantInfo& v) {
  FrameOptions fo;
  const RenderSettings rs = v.settings_for(sc.render);
  fo.filter = rs.filter;
  fo.halo = rs.halo;
  fo.schedule = std::string(schedule_name(rs.schedule));
  fo.early_termination = rs.early_termination;
  fo.precomposite = v.precomposite;
  fo.exact_node_sampling = rs.node_sampling == NodeSampling::exact;
  fo.nodes_by_size = rs.node_order == NodeOrder::size;
  fo.fetch_surrounding = rs.surrounding_voxels == SurroundingVoxels::fetched;
  fo.shading = sc.shading.has_value();
  fo.lights = sc.shading ? static_cast<uint32_t>(sc.shading->lights.size()) : 0;
  fo.table_shading = sc.shading && sc.shading->table();
  fo.shading_table_entries = fo.table_shading ? sc.shading->table_entries() : 0;
  return fo;
}

Layout frame_layout(const PlatformSpec& spec, const Dims& dims) {
  return family_of(spec).layout(spec, dims);
}

void add_octrees(OctreeStore& store, const PlatformSpec& spec, const Volume& vol, double threshold,
                 const std::vector<std::string>& variants) {
  if (!family_of(spec).takes_host_plans())
    return;
  Layout L;
  try {
    L = frame_layout(spec, vol.dims);
  } catch (const InputError&) {
    return; // each frame refuses it (render)
  }
  if (L.padded())
    return;
  for (const std::string& name : variants) {
    const VariantInfo* v = nullptr;
    try {
      v = &find_variant(name);
    } catch (const InputError&) {
      continue;
    }
    if (!v->octree)
      continue;
    try {
      store.add(vol, L, *v->octree, threshold);
    } catch (const std::invalid_argument&) {
      // an octree this layout cannot have (a block side above 256): the
      // variant's frame builds its own and refuses, as it would alone
    }
  }
}

RenderOutcome render(Simulation& sim, const RenderRequest& req) {
  const auto wall0 = std::chrono::steady_clock::now();
  RenderOutcome out;
  out.variant = &find_variant(req.variant);
  out.family = &family_of(sim.spec());
  out.scene = req.scene;
  out.scene.render = out.variant->settings_for(req.scene.render); // what the frame runs with
  out.fidelity = req.fidelity;
  out.ideal = req.ideal;
  out.mimd_options = req.mimd;
  out.command_line = req.command_line;
  out.platform = platform_facts(sim, *out.family);

  Volume loaded;
  if (!req.volume)
    loaded = load_scene_volume(req.scene);
  const Volume& vol = req.volume ? *req.volume : loaded;
  out.volume_source = vol.source;
  out.volume_resampling = vol.resampling;
  out.volume_dims = vol.dims;
  out.volume_voxels = vol.size();
  out.layout = frame_layout(sim.spec(), vol.dims);
  refuse_what_cannot_run(*out.variant, out.layout, *out.family);
  std::optional<Classified> own;
  if (!req.classified)
    own = classify(vol, req.scene.opacity, req.scene.intensity, req.scene.shading);
  const Classified& cls = req.classified ? *req.classified : *own;

  FrameOptions fo = frame_options(out.scene, *out.variant);
  fo.balance_by_work = req.mimd.balance_by_work;
  fo.progress = req.progress;
  fo.host_threads = req.host_threads;
  if (!req.compare_with_raycaster) {
    fo.classified_read = req.release_classified;
    fo.volume_read = req.release_volume;
  }
  out.sample_cycles = KernelCosts::from(sim.spec()).sample(fo.filter, fo.table_shading);
  const FrameInputs in{{out.layout, vol, cls, req.scene.view_deg, fo, req.scene.threshold},
                       out.variant->octree,
                       BalanceOptions{out.scene.render.slack, out.scene.render.dynamic_nodes,
                                      out.scene.render.static_balancing == StaticBalancing::passes},
                       req.mimd,
                       req.octrees,
                       req.vp_plan};
  out.family->run(sim, in, req.fidelity, req.timeline, out);
  out.image = out.frame.image;
  if (req.compare_with_raycaster)
    check_image(cls, out);
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  out.report = report_json(out);
  return out;
}

void HostInputs::lend_to(RenderRequest& req) const {
  req.volume = &volume;
  req.classified = &classified;
  req.octrees = &octrees;
  req.vp_plan = vp_plan ? &*vp_plan : nullptr;
}

void HostInputs::lend_to_lone_frame(RenderRequest& req) {
  lend_to(req);
  req.release_classified = [this] {
    std::vector<float>().swap(classified.opacity);
    std::vector<float>().swap(classified.intensity);
    std::vector<uint8_t>().swap(classified.code);
  };
  req.release_volume = [this] {
    std::vector<float>().swap(volume.v); // dims, source and resampling stay for the report
  };
}

namespace {

// A lone frame's VP plan on `dims`, or none when the layout refuses it
// (the frame refuses it, as without).
std::optional<VpPlan> plan_ahead(const PlatformSpec& spec, const Scene& scene, const VariantInfo& lone,
                                 const Dims& dims, std::stop_token stop, unsigned threads, HostTeam* team) {
  Layout L;
  try {
    L = frame_layout(spec, dims);
    refuse_what_cannot_run(lone, L, family_of(spec));
  } catch (const InputError&) {
    return std::nullopt;
  }
  const FrameOptions fo = frame_options(scene, lone);
  return plan_vp_order(L, scene.view_deg, fo.schedule, threads, std::move(stop), team);
}

// HostInputsAhead's work, in render()'s order; Stopped between its steps
// once `stop` is requested. A lone frame's VP plan is made first when the
// volume's header gives its dims, so that the colouring's lists are gone
// before the volume and its classification come (they were the run's peak
// beside them); its program (variant 0's) reads the classified volume
// only, so the voxels go once classified.
std::unique_ptr<HostInputs> make_host_inputs(const PlatformSpec& spec, const RenderRequest& req,
                                             const std::vector<std::string>& variants, bool lone_frame,
                                             const SceneOfVolume& scene_of, std::stop_token stop, unsigned threads,
                                             HostTeam* team, bool* planned) {
  const auto go_on = [&stop] {
    if (stop.stop_requested())
      throw Stopped();
  };
  go_on();
  const VariantInfo* lone = lone_frame ? &find_variant(req.variant) : nullptr;
  const bool plans = lone && !lone->octree && family_of(spec).takes_host_plans();
  auto h = std::make_unique<HostInputs>();
  if (plans && !scene_of) // what the volume decides of the scene is not known before it is read
    if (const auto header = peek_volume(req.scene.volume_source, req.scene.raw))
      h->vp_plan = plan_ahead(spec, req.scene, *lone, header->dims, stop, threads, team);
  if (planned && team)
    team->end(*planned); // HostInputsAhead::plan_before_platform
  go_on();
  h->volume = load_scene_volume(req.scene);
  h->scene = req.scene;
  if (scene_of)
    scene_of(h->volume, h->scene);
  const Scene& sc = h->scene;
  if (req.admit_volume)
    h->host_case = req.admit_volume(h->volume, sc, team); // before the heavy work: it may refuse the run
  go_on();
  // A lone SIMD frame without the ray caster reads the classification
  // through its PE blocks only (an octree frame's moved nodes and exact
  // keep flags too): the codes do when there are.
  const bool simd_lone = lone && family_of(spec).takes_host_plans();
  const ClassifyFor want =
      simd_lone && !req.compare_with_raycaster ? ClassifyFor::codes_when_they_do : ClassifyFor::pairs;
  h->classified = classify(h->volume, sc.opacity, sc.intensity, sc.shading, team, want);
  go_on();
  if (!lone) // a lone frame builds its own, a PE at a time: a store holds every PE's for the run
    add_octrees(h->octrees, spec, h->volume, sc.threshold, variants);
  if (!plans)
    return h;
  std::vector<float>().swap(h->volume.v); // dims, source and resampling stay for the report
  if (h->vp_plan && h->vp_plan->layout.vol != h->volume.dims)
    h->vp_plan.reset(); // the header's dims were not the volume's (a resampled one)
  if (!h->vp_plan) {
    go_on();
    h->vp_plan = plan_ahead(spec, sc, *lone, h->volume.dims, stop, threads, team);
  }
  return h;
}

} // namespace

// Whether a lone frame's colouring (its edges and lists, 16 bytes a
// voxel) outweighs the platform's host-memory estimate 8 times
// (HostInputsAhead::plan_before_platform).
bool colouring_outweighs_platform(const PlatformSpec& spec, const RenderRequest& req, bool lone_frame,
                                  const SceneOfVolume& scene_of) {
  if (!lone_frame || scene_of)
    return false;
  try {
    const VariantInfo& v = find_variant(req.variant);
    const auto header = peek_volume(req.scene.volume_source, req.scene.raw);
    if (v.octree || !family_of(spec).takes_host_plans() || !header)
      return false;
    const uint64_t voxels = uint64_t{header->dims[0]} * header->dims[1] * header->dims[2];
    HostMemoryCase lean;
    lean.lean_platform = true;
    return 16 * voxels > 8 * host_memory_estimate_bytes(spec, {0, 0, 0}, v, lean);
  } catch (const InputError&) {
    return false; // the frame says what is wrong
  }
}

HostInputsAhead::HostInputsAhead(const PlatformSpec& spec, const RenderRequest& req,
                                 const std::vector<std::string>& variants, bool lone_frame,
                                 SceneOfVolume scene_of) {
  // The thread has its own copies: the caller's may go (a refused platform).
  // One host thread (--host-threads 1): none of its own, the work at get().
  if (req.host_threads > 1) {
    plan_first_ = colouring_outweighs_platform(spec, req, lone_frame, scene_of);
    try {
      team_ = std::make_shared<HostTeam>();
      made_ = std::async(std::launch::async, [=, team = team_, stop = stop_.get_token(), planned = &planned_] {
        struct Closing { // however the work ends, get()'s caller stops helping
          HostTeam& team;
          ~Closing() { team.close(); }
        } closing{*team};
        return make_host_inputs(spec, req, variants, lone_frame, scene_of, stop, req.host_threads - 1, team.get(),
                                planned); // this outlives the thread: its destructor waits for it
      });
      return;
    } catch (const std::system_error&) {
      team_.reset();
    }
  }
  made_ = std::async(std::launch::deferred, make_host_inputs, spec, req, variants, lone_frame, std::move(scene_of),
                     stop_.get_token(), req.host_threads, nullptr, nullptr);
}

void HostInputsAhead::plan_before_platform() {
  if (team_ && plan_first_)
    team_->help(&planned_); // until the plan is made (or the thread's work is over: close)
}

HostInputsAhead::~HostInputsAhead() {
  if (!made_.valid() || made_.wait_for(std::chrono::seconds(0)) == std::future_status::deferred)
    return; // got, or never started
  stop_.request_stop();
  made_.wait();
}

std::unique_ptr<HostInputs> HostInputsAhead::get() {
  if (team_)
    team_->help(); // until the thread's work is over
  return made_.get();
}

} // namespace pwsim
