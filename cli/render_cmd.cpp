#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

#include "admission.hpp"
#include "commands.hpp"
#include "frame_child.hpp"
#include "frame_runner.hpp"
#include "progress.hpp"
#include "errors.hpp"
#include "family.hpp"
#include "machine_change.hpp"
#include "render.hpp"
#include "setting_options.hpp"
#include "variants.hpp"

namespace pwsim::cli {

namespace {

// Where a render option acts: MIMD platforms only or both families, and
// the balancing of the rows it acts on (none: every row).
struct OptionScope {
  bool mimd_only = true;
  std::optional<Balancing> balancing;
  std::string words; // "MIMD platforms, dynamically balanced variants"
};

struct RenderArgs {
  std::string platform;
  std::string scene;
  std::string volume;
  std::string variant = "0";
  std::string view;
  std::string variants; // --variants V,V,...: several frames in one process
  std::string views;    // --views "RX,RY,RZ;...": the same
  std::vector<std::string> machine; // --machine NAME=VALUE
  SettingOptions settings; // --set and the render settings' options (setting_options.hpp)
  std::optional<double> threshold;
  std::string image;
  std::string float_image;
  std::string report;
  std::string fidelity; // empty: the family's default (fidelity_of)
  std::vector<std::string> ideal; // --ideal PART
  bool ablate = false;            // --ablate: each frame also with each part free
  bool no_reference = false;
  std::vector<std::string> cfg;
  MimdOptions mimd;
  std::string balance_by = "nodes";
  bool dump_scene = false;
  std::string timeline;     // --timeline FILE.json
  std::string timeline_pes; // --timeline-pes LIST
  bool keep_going = false;  // --keep-going: a refused frame is listed, the run goes on
  unsigned host_threads = 0; // --host-threads: 0 = every core
  AdmissionOptions admission; // --host-memory, --ignore-host-memory
  // The MIMD program's options and --balance-by, as parsed: where each acts
  // (refuse_options_acting_nowhere).
  std::vector<std::pair<const CLI::Option*, OptionScope>> scoped;
};

std::string replace_ext(const std::string& path, const std::string& ext) {
  return std::filesystem::path(path).replace_extension(ext).string();
}

RenderRequest make_request(const RenderArgs& a) {
  RenderRequest req;
  req.scene = a.settings.load(a.scene);
  if (!a.volume.empty())
    req.scene.volume_source = a.volume;
  if (req.scene.volume_source.empty())
    throw InputError("render: give --scene FILE or --volume NAME (or --set volume.source=NAME)");
  if (!a.view.empty())
    req.scene.view_deg = parse_view(a.view, "--view");
  if (a.threshold)
    req.scene.threshold = *a.threshold;
  req.variant = a.variant;
  req.fidelity = a.fidelity == "reference" ? Fidelity::reference : Fidelity::fast; // SIMD; MIMD: mimd_fidelity
  req.ideal = ideal_parts(a.ideal);
  req.compare_with_raycaster = !a.no_reference;
  req.mimd = a.mimd;
  req.mimd.balance_by_work = a.balance_by == "work";
  req.command_line = command_line();
  req.host_threads = host_threads(a.host_threads);
  return req;
}

// --timeline: the path is checked before the run (a bad one costs no
// simulation), the file written after it.
std::unique_ptr<Timeline> make_timeline(const RenderArgs& a, const std::string& path, const Simulation& sim,
                                        const RenderRequest& req) {
  if (path.empty())
    return nullptr;
  check_writable(path);
  const auto pes = static_cast<uint32_t>(sim.spec().params().pe_count);
  TimelineOptions to;
  if (!a.timeline_pes.empty())
    to.pes = parse_pe_list(a.timeline_pes, pes);
  family_of(sim.spec()).timeline_options(to, pes);
  const Vec3& v = req.scene.view_deg;
  to.about = {{"pwsim_version", version()},
              {"platform", sim.spec().file()},
              {"variant", req.variant},
              {"volume", req.scene.volume_source},
              {"view_deg", std::to_string(v[0]) + "," + std::to_string(v[1]) + "," + std::to_string(v[2])}};
  return std::make_unique<Timeline>(pes, std::move(to));
}

void write_timeline(const Timeline* t, const std::string& path, nlohmann::json& report) {
  if (!t)
    return;
  write_stream_atomically(path, [t](std::ostream& out) { t->write(out); });
  report["timeline"] = {{"file", path}, {"events", t->event_count()}};
}

// The summary on stdout.
void print_summary(const RenderOutcome& r) {
  const Vec3& view = r.scene.view_deg;
  std::printf("pwsim %s render: %s on %s (%" PRId64 " PEs), variant %s, view %g,%g,%g, %s, %s\n", version(),
              r.volume_source.c_str(), r.platform.file.c_str(), r.platform.pes, r.variant->name.c_str(), view[0],
              view[1], view[2], filter_name(r.scene.render.filter).c_str(), r.family->summary_run(r).c_str());
  std::printf("  simulated: rotation %.6f s, compositing %.6f s, total %.6f s (pre-processing %.6f s, apart)\n",
              r.frame.rotation_s, r.frame.compositing_s, r.total_s(), r.frame.preprocessing_s);
  const TimeByKind& k = r.frame_by_kind;
  const double t = r.total_s() > 0 ? r.total_s() : 1.0;
  std::printf("  frame by kind: compute %.1f %%, communication %.1f %% (contention %.1f %%), synchronisation %.1f %%; "
              "imbalance %.1f %%%s%s\n",
              100 * k.compute / t, 100 * k.communication / t, 100 * k.contention / t, 100 * k.synchronisation / t,
              100 * k.imbalance / t, r.platform.mimd ? " (MIMD: means over the PEs)" : "",
              r.ideal.any() ? "; ideal parts made free" : "");
  std::fputs(r.family->summary_traffic(r).c_str(), stdout);
  if (r.check)
    std::printf("  vs ray caster: max |diff| %.3g, RMSE(8-bit) %.4f, PSNR %.1f dB; ray caster %.3g samples/s\n",
                r.check->vs_reference.max_abs_diff_float, r.check->vs_reference.rmse_8bit,
                r.report["image"]["psnr_db_vs_reference"].get<double>(), r.check->raycaster.samples_per_s);
  std::printf("  wall %.3f s, peak memory %.1f MB\n", r.report["wall_s"].get<double>(),
              static_cast<double>(peak_rss_bytes()) / 1e6);
}

std::vector<std::string> split_list(const std::string& text, char sep, const std::string& what) {
  std::vector<std::string> out;
  size_t from = 0;
  while (from <= text.size()) {
    const size_t to = std::min(text.find(sep, from), text.size());
    if (to > from)
      out.push_back(text.substr(from, to - from));
    from = to + 1;
  }
  if (out.empty())
    throw InputError("render: " + what + " '" + text + "' is an empty list");
  return out;
}

// The frames of a run: each (variant, view) of --variants x --views, or
// the one of --variant and --view (or the scene's view).
std::vector<FrameSpec> frames_of(const RenderArgs& a, const Vec3& scene_view) {
  // --variant names one variant; --variants a list (unknown names: one
  // line, exit 2).
  std::vector<std::string> variants = a.variants.empty() ? std::vector<std::string>{a.variant}
                                                         : split_list(a.variants, ',', "--variants");
  for (const auto& v : variants)
    find_variant(v);
  std::vector<Vec3> views;
  if (a.views.empty())
    views.push_back(scene_view);
  else
    for (const auto& v : split_list(a.views, ';', "--views"))
      views.push_back(parse_view(v, "--views"));
  std::vector<FrameSpec> frames;
  for (const auto& variant : variants)
    for (const Vec3& view : views) {
      frames.push_back({variant, view, std::nullopt});
      if (a.ablate) // the frame again with each part of the machine free
        for (const IdealParts free : {IdealParts{true, false, false}, IdealParts{false, true, false},
                                      IdealParts{false, false, true}})
          frames.push_back({variant, view, free});
    }
  return frames;
}

// Image file k of a run of several frames: the stem, then -<variant>-<k>.
std::string frame_file(const std::string& path, const std::string& variant, size_t k, bool many) {
  if (!many || path.empty())
    return path;
  const std::filesystem::path p(path);
  return (p.parent_path() / (p.stem().string() + "-" + variant + "-" + std::to_string(k) + p.extension().string()))
      .string();
}

// --image writes the PNG and the float image beside it; --float-image
// alone writes only the float image. A frame of several (variant not
// empty) gets -<variant>-<k> in its names.
std::pair<std::string, std::string> frame_images(const RenderArgs& a, const std::string& variant, size_t k) {
  const bool many = !variant.empty();
  return {frame_file(a.image, variant, k, many),
          frame_file(!a.float_image.empty() ? a.float_image
                     : !a.image.empty()      ? replace_ext(a.image, ".exr")
                                             : std::string(),
                     variant, k, many)};
}

// Every file a run writes, checked before it runs (a bad path or name
// costs no simulation, and is not taken for a frame --keep-going lists as
// refused): the report, each frame's images and timeline.
void check_outputs(const RenderArgs& a, const std::vector<FrameSpec>& frames, bool many) {
  check_writable(a.report);
  for (size_t k = 0; k < frames.size(); ++k) {
    const std::string variant = many ? frames[k].variant : std::string();
    const auto [png, exr] = frame_images(a, variant, k);
    for (const std::string& image : {png, exr})
      if (!image.empty()) {
        check_image_name(image);
        check_writable(image);
      }
    check_writable(frame_file(a.timeline, variant, k, many));
  }
}

// The frame's images, written; their paths go in the report.
void write_frame_images(const RenderArgs& a, const Image& img, const std::string& variant, size_t k,
                        nlohmann::json& report) {
  const auto [png, exr] = frame_images(a, variant, k);
  if (!png.empty()) {
    write_image(img, png);
    report["image"]["file"] = png;
  }
  if (!exr.empty()) {
    write_image(img, exr);
    report["image"]["float_file"] = exr;
  }
}

void add_ablations(std::vector<FrameRecord>& records);

int run_frames(const RenderArgs& a, const RenderRequest& req, std::vector<FrameSpec> frames,
               std::chrono::steady_clock::time_point wall0);

// A lone frame's admission: the options, and what the host-memory
// estimate knows of the run (HostMemoryCase).
AdmissionOptions lone_admission(const RenderArgs& a, const RenderRequest& req, const SimulationOptions& so) {
  AdmissionOptions admission = a.admission;
  admission.host_case.lone_without_reference = !req.compare_with_raycaster;
  admission.host_case.lean_platform = so.lean_xnet;
  admission.refined_after_read = true; // admit_volume, once the volume is read
  return admission;
}

void check_float_image_name(const RenderArgs& a) {
  if (!a.float_image.empty() && !a.float_image.ends_with(".exr") && !a.float_image.ends_with(".tif") &&
      !a.float_image.ends_with(".tiff"))
    throw InputError("--float-image '" + a.float_image + "': the float image is .exr or .tif (--image writes the PNG)");
}

void refuse_options_acting_nowhere(const RenderArgs& a);

int run(const RenderArgs& a) {
  const auto wall0 = std::chrono::steady_clock::now();
  RenderRequest req = make_request(a);
  if (a.dump_scene) {
    if (!a.views.empty() || !a.variants.empty() || a.ablate)
      throw InputError("--dump-scene prints one scene (one view; the variant is not part of it): give --view, not "
                       "--views or --variants");
    std::fputs(scene_toml(req.scene).c_str(), stdout);
    return 0;
  }
  if (a.platform.empty())
    throw InputError("render: --platform FILE is required (only --dump-scene runs without it)");
  check_float_image_name(a);
  refuse_options_acting_nowhere(a);
  // --views or --variants: a run of frames, even of one, so the frame is
  // the one named and the report the list the options promise.
  if (a.ablate && !a.ideal.empty())
    throw InputError("render: --ablate runs each frame with each part free in turn: give it without --ideal");
  if (!a.views.empty() || !a.variants.empty() || a.ablate) {
    const auto frames = frames_of(a, req.scene.view_deg);
    check_outputs(a, frames, true);
    return run_frames(a, req, frames, wall0);
  }
  check_outputs(a, {{req.variant, req.scene.view_deg, std::nullopt}}, false);
  SimulationOptions so;
  so.simgrid_cfg = a.cfg;
  so.lean_xnet = a.fidelity != "reference"; // no private link a PE (lean_xnet.hpp)
  so.mimd_fidelity = a.fidelity == "fast" ? Fidelity::fast : Fidelity::reference; // MIMD: reference unless asked
  PlatformSpec spec = load_platform(a.platform, a.machine);
  const AdmissionOptions admission = lone_admission(a, req, so);
  const uint64_t have = admit_run(spec, req.scene, {req.variant}, admission); // what the dims decide, before the read
  // What the volume decides (its octree's nodes), once read and before the heavy work.
  req.admit_volume = [spec, admission, have, variant = req.variant](const Volume& vol, const Scene& sc, HostTeam* team) {
    return admit_volume(spec, sc, vol, variant, admission, have, team);
  };
  // The volume, its classification and the frame's VP plan are made on a
  // thread of their own while SimGrid loads the platform on this one.
  HostInputsAhead ahead(spec, req, {req.variant}, true);
  ahead.plan_before_platform(); // a big frame's colouring first, alone: the run's peak
  Simulation sim(std::move(spec), so);
  // A progress line for frames above 128^3 voxels (a VP step a voxel of
  // every PE), on a terminal (cli/progress.hpp).
  std::unique_ptr<Progress> progress;
  const auto pes = static_cast<uint64_t>(sim.spec().params().pe_count);
  if (isatty(STDERR_FILENO) == 1) // only the SIMD rotation reports its steps
    req.progress = [&progress, pes](uint64_t done, uint64_t total) {
      if (total * pes <= uint64_t{128} * 128 * 128)
        return;
      if (!progress)
        progress = std::make_unique<Progress>("render", "steps", total);
      progress->step(done);
    };
  const auto timeline = make_timeline(a, a.timeline, sim, req); // its refusals come before the frame's, as ever
  req.timeline = timeline.get();
  const std::unique_ptr<HostInputs> host = ahead.get();
  host->lend_to_lone_frame(req);
  RenderOutcome out = render(sim, req);
  progress.reset();
  auto& j = out.report;
  write_timeline(timeline.get(), a.timeline, j);
  write_frame_images(a, out.image, "", 0, j);
  j["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  j["host_memory_estimate_bytes"] = host_memory_estimate_bytes(
      sim.spec(), out.volume_dims, *out.variant, host->host_case.value_or(host_case_of(req.scene, admission.host_case)));
  if (!a.report.empty())
    write_file_atomically(a.report, j.dump(2) + "\n");
  print_summary(out);
  return exit_after_outputs(0);
}

// Several frames in one process, by the runner `tables` shares
// (frame_runner.hpp): the platform loaded, the volume read and classified,
// and the octree variants' octrees built, once (each frame still builds
// its own assignment), each frame then run in a child process of its own
// (its numbers are a lone run's, bit for bit); --report holds {"frames":
// [...]}, one report per frame in order; --image and --float-image get
// -<variant>-<k> before their extension; each frame's summary is printed
// and its timeline written. With --keep-going a frame pwsim refuses (bad
// input for that frame: it does not fit, the variant cannot run there) is
// listed as {"variant", "view_deg", "error"} and the run goes on; without
// it the run stops there, as a single frame's would.
int run_frames(const RenderArgs& a, const RenderRequest& req, std::vector<FrameSpec> frames,
               std::chrono::steady_clock::time_point wall0) {
  FrameRunSetup setup;
  setup.command = "render";
  setup.platform = a.platform;
  setup.machine = a.machine;
  setup.request = req;
  setup.simulation.simgrid_cfg = a.cfg;
  setup.simulation.lean_xnet = a.fidelity != "reference"; // no private link a PE (lean_xnet.hpp)
  setup.simulation.mimd_fidelity = a.fidelity == "fast" ? Fidelity::fast : Fidelity::reference;
  setup.admission = a.admission;
  setup.admission.keep_going = a.keep_going;
  setup.admission.host_case.lean_platform = setup.simulation.lean_xnet;
  FrameRunner runner(std::move(setup), std::move(frames));
  FrameHooks hooks;
  hooks.run = [&a](Simulation& sim, const RenderRequest& fr, size_t k) {
    const std::string tl = frame_file(a.timeline, fr.variant, k, true);
    const auto timeline = make_timeline(a, tl, sim, fr);
    RenderRequest with = fr;
    with.timeline = timeline.get();
    RenderOutcome out = render(sim, with);
    write_timeline(timeline.get(), tl, out.report);
    return out;
  };
  hooks.print = print_summary;
  hooks.done = [&a](FrameOutput& f, const FrameSpec& frame, size_t k) {
    write_frame_images(a, f.image, frame.variant, k, f.report);
  };
  std::vector<FrameRecord> records = runner.run(hooks);
  if (a.ablate)
    add_ablations(records);
  if (!a.report.empty())
    write_file_atomically(a.report, frames_json(records, std::chrono::duration<double>(
                                                             std::chrono::steady_clock::now() - wall0)
                                                             .count())
                                        .dump(2) + "\n");
  // With --keep-going a refusal is a result (the workflow records that a
  // configuration does not fit), even when every frame is refused.
  return exit_after_outputs(0);
}

// --ablate: each frame is followed by its three ablations (frames_of).
// The frame's report gains "ablation": each part's frame time free and
// the saving, and the bottleneck, the part whose removal saves the most;
// the same in a line on stdout.
void add_ablations(std::vector<FrameRecord>& records) {
  static constexpr const char* parts[] = {"network", "compute", "sync"};
  for (size_t k = 0; k + 3 < records.size(); k += 4) {
    nlohmann::json& base = records[k].output.report;
    if (records[k].refused || !base.contains("time_s"))
      continue;
    const double total = base["time_s"]["total"].get<double>();
    nlohmann::json ab = nlohmann::json::object();
    std::string best;
    double saving_best = -1;
    std::string line;
    for (size_t i = 0; i < 3; ++i) {
      const nlohmann::json& r = records[k + 1 + i].output.report;
      if (records[k + 1 + i].refused || !r.contains("time_s"))
        continue;
      const double t = r["time_s"]["total"].get<double>();
      // What the part's removal saved beyond its own time (0 on a SIMD
      // machine, to rounding; on a MIMD machine the overlap of that part
      // with the others' work, negative when the others waited on it).
      static constexpr const char* kinds[] = {"communication", "compute", "synchronisation"};
      const double own = base["time_s"]["frame_by_kind"][kinds[i]].get<double>();
      ab[parts[i]] = {{"total_s", t}, {"saving_s", total - t}, {"overlap_s", t - (total - own)}};
      if (total - t > saving_best) {
        saving_best = total - t;
        best = parts[i];
      }
      char buf[128];
      std::snprintf(buf, sizeof buf, "%s%s free %.6f s (saves %.1f %%)", line.empty() ? "" : ", ", parts[i], t,
                    total > 0 ? 100 * (total - t) / total : 0.0);
      line += buf;
    }
    if (best.empty())
      continue;
    ab["bottleneck"] = best;
    base["ablation"] = ab;
    std::printf("ablation of frame %zu (variant %s): frame %.6f s; %s; bottleneck: %s\n", k,
                records[k].frame.variant.c_str(), total, line.c_str(), best.c_str());
  }
}

// The MIMD platforms' options: the work-stealing seed, the send buffering
// and the stealing's chunks and patience. Each but the seed (the run's,
// printed in every MIMD report) records where it acts.
void add_mimd_options(CLI::App& app, RenderArgs& a) {
  MimdOptions& m = a.mimd;
  app.add_option("--seed", m.seed, "MIMD platforms: seed of the work-stealing victim choice (printed, in the report)")
      ->check(seed_number())
      ->capture_default_str();
  const OptionScope every{true, std::nullopt, "MIMD platforms, permutation-warping variants"};
  const OptionScope stealing{true, Balancing::dynamic, "MIMD platforms, dynamically balanced variants"};
  a.scoped.emplace_back(app.add_option("--flush-records", m.flush_records,
                                       "MIMD platforms: samples a PE buffers per destination before it sends them")
                            ->check(CLI::Range(1u, 1u << 24))
                            ->capture_default_str(),
                        every);
  a.scoped.emplace_back(app.add_option("--own-chunk", m.own_chunk,
                                       "MIMD platforms: items a PE takes from its own list at a time")
                            ->check(CLI::Range(1u, 1u << 24))
                            ->capture_default_str(),
                        every);
  a.scoped.emplace_back(app.add_option("--steal-chunk", m.steal_chunk,
                                       "MIMD platforms, variant dynamic: most items one steal takes")
                            ->check(CLI::Range(1u, 1u << 24))
                            ->capture_default_str(),
                        stealing);
  a.scoped.emplace_back(
      app.add_option("--steal-attempts", m.steal_attempts,
                     "MIMD platforms, variant dynamic: failed probes in a row before a PE stops stealing")
          ->check(CLI::Range(0u, 1u << 24))
          ->capture_default_str(),
      stealing);
}

// A scoped option given on a run none of whose frames it acts on is
// refused before anything runs, naming where it does act (as a render
// setting is: admission.hpp, refuse_settings_acting_nowhere).
void refuse_options_acting_nowhere(const RenderArgs& a) {
  std::vector<const std::pair<const CLI::Option*, OptionScope>*> given;
  for (const auto& s : a.scoped)
    if (s.first->count() > 0)
      given.push_back(&s);
  if (given.empty())
    return;
  const bool mimd = load_platform(a.platform, a.machine).mimd();
  const std::vector<std::string> variants =
      a.variants.empty() ? std::vector<std::string>{a.variant} : split_list(a.variants, ',', "--variants");
  for (const auto* s : given) {
    const OptionScope& scope = s->second;
    bool acts = false;
    for (const auto& name : variants) {
      const VariantInfo& v = find_variant(name);
      const bool family = !scope.mimd_only || mimd;
      const bool row = !scope.balancing || (v.octree && v.octree->balancing == *scope.balancing);
      acts = acts || (family && row && v.paper_row()); // another algorithm's rows (shear-warp) read none of them
    }
    if (!acts)
      throw InputError("render: " + s->first->get_name() + " acts on no frame of this run (" +
                       (a.variants.empty() ? "variant " + a.variant : "variants " + a.variants) + " on a " +
                       (mimd ? "MIMD" : "SIMD") + " platform, " + a.platform + "): it acts on " + scope.words);
  }
}

} // namespace

Runner add_render(CLI::App& app) {
  auto a = std::make_shared<RenderArgs>();
  app.add_option("--platform", a->platform, "platform XML file (required unless --dump-scene)");
  app.add_option("--scene", a->scene, "scene file (TOML)");
  app.add_flag("--dump-scene", a->dump_scene,
               "print the resolved scene (every default filled in, the options applied) as TOML and exit");
  app.add_option("--volume", a->volume, "volume: a built-in (box64, ball64, ml64, brain64, ...) or a file; overrides the scene");
  auto* variant = app.add_option("--variant", a->variant, "algorithm variant: " + variant_names() + " (pwsim variants)")
                      ->capture_default_str();
  app.add_option("--variants", a->variants, "several variants V,V,...: one frame each (x every --views), in one process")
      ->excludes(variant);
  app.add_option("--threshold", a->threshold, "empty-voxel threshold; overrides the scene")->check(finite_number());
  auto* view = app.add_option("--view", a->view, "view rotation RX,RY,RZ in degrees; overrides the scene");
  app.add_option("--views", a->views,
                 "several views \"RX,RY,RZ;...\": one frame each (x every --variants), the platform loaded and the "
                 "volume classified once, each frame in a forked child (the same numbers as a lone run); with "
                 "--views or --variants (even of one entry) --report holds {\"frames\": [...]}")
      ->excludes(view);
  app.add_flag("--keep-going", a->keep_going,
               "several frames: a frame pwsim refuses (it does not fit, the variant cannot run there) is listed in "
               "the report as {\"variant\", \"view_deg\", \"error\"} and said on stderr, and the other frames run "
               "(exit status 0, also when every frame is refused: the list says so)");
  a->settings.add_to(app);
  add_machine_option(app, a->machine);
  app.add_option("--image", a->image, "write the image: PNG (8-bit), and the float image beside it (.exr)");
  app.add_option("--float-image", a->float_image, "where to write the float image (.exr, .tif): C in channel Y (premultiplied grey) and A");
  app.add_option("--report", a->report, "write the JSON run report");
  auto* timeline = app.add_option("--timeline", a->timeline,
                 "write a Chrome Trace Event file (open in ui.perfetto.dev or chrome://tracing): every machine "
                 "operation in simulated microseconds; SIMD: a track per unit and per phase, load-balancing "
                 "transfers as arrows between PEs; MIMD: a track per PE");
  auto* timeline_pes = app.add_option("--timeline-pes", a->timeline_pes,
                 "PEs the timeline traces, e.g. 0-15,64 (MIMD: their tracks; SIMD: the ends of the arrows); "
                 "default SIMD every PE, MIMD every PE up to 256 and above that one per group of PEs/256");
  timeline_pes->needs(timeline);
  app.add_option("--fidelity", a->fidelity,
                 "fast or reference; default fast on SIMD platforms (one SimGrid activity per link class and "
                 "step), reference on MIMD ones (one SimGrid communication per message; fast: each link shared by its messages)")
      ->check(CLI::IsMember({"fast", "reference"}));
  add_ideal_option(app, a->ideal);
  app.add_flag("--ablate", a->ablate,
               "run each frame four times: as it is, then with the network, the compute and the synchronisation "
               "free in turn (--ideal); a run of frames (--report holds {\"frames\": [...]}, each ablated frame's "
               "report naming its \"ideal\" part), and the summary names the bottleneck: the part whose removal "
               "saves the most");
  app.add_flag("--no-reference", a->no_reference, "do not run the sequential ray caster to compare");
  app.add_option("--cfg", a->cfg, "SimGrid setting name:value (repeatable)");
  a->scoped.emplace_back(
      app.add_option("--balance-by", a->balance_by,
                     "static balancing: nodes (the paper's criterion) or work (the rotation's predicted cycles; on "
                     "SIMD platforms resampling plus sends from the platform's cycle costs)")
          ->check(CLI::IsMember({"nodes", "work"}))
          ->capture_default_str(),
      OptionScope{false, Balancing::static_slack, "statically balanced variants"});
  add_mimd_options(app, *a);
  add_host_threads_option(app, a->host_threads);
  add_admission_options(app, a->admission);
  return [a] { return run(*a); };
}

} // namespace pwsim::cli
