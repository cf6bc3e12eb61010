// `pwsim shear-warp`: a scene drawn by the sequential shear-warp renderer
// (algorithms/core/shear_warp.hpp), no machine simulated: the image, its
// factorisation and its work, and its distance from the ray caster.
// docs/shear-warp.md compares it with VolPack and permutation warping.
#include <cmath>
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "classify.hpp"
#include "commands.hpp"
#include "errors.hpp"
#include "image.hpp"
#include "raycast.hpp"
#include "render.hpp"
#include "scene.hpp"
#include "shear_warp.hpp"
#include "shear_warp_mimd.hpp"
#include "shear_warp_smp.hpp"
#include "simulation.hpp"

namespace pwsim::cli {

namespace {

struct ShearWarpArgs {
  std::string scene, volume, view, image, json, platform;
  std::vector<std::string> sets;
  bool rle = false, premultiplied = false, no_correction = false, no_clip = false, no_reference = false;
  double termination = 1.0;
  uint32_t scanlines_per_task = 1, tile = 32;
};

nlohmann::json by_kind(const TimeByKind& k) {
  return {{"compute", k.compute},       {"communication", k.communication}, {"synchronisation", k.synchronisation},
          {"contention", k.contention}, {"imbalance", k.imbalance}};
}

// Lacroute's shared-memory formulation on a bus platform (shear_warp_smp.hpp).
nlohmann::json run_smp(Simulation& sim, const std::string& file, const Classified& cls, const Vec3& view,
                       const ShearWarpOptions& o, const ShearWarpArgs& a, Image& img) {
  if (!o.clip_depth || o.premultiplied || !o.opacity_correction)
    throw InputError("shear-warp --platform " + file + ": the parallel program takes pwsim's resampling choices "
                     "only (no --premultiplied, --no-opacity-correction or --no-depth-clip)");
  ShearWarpSmpOptions so;
  so.render = o;
  so.scanlines_per_task = a.scanlines_per_task;
  so.tile = a.tile;
  ShearWarpSmpReport rep;
  const FrameResult fr = render_shear_warp_smp(sim, cls, view, so, &rep);
  img = fr.image;
  const double total = fr.rotation_s + fr.compositing_s;
  nlohmann::json busiest = by_kind(rep.busiest);
  busiest["pe"] = rep.busiest_pe;
  return {{"file", file},
          {"pes", sim.mimd_machine().pe_count()},
          {"formulation", "shared memory: scanline tasks from a shared counter, then warp tiles"},
          {"time_s",
           {{"rotation", fr.rotation_s},
            {"compositing", fr.compositing_s},
            {"total", total},
            {"frame_by_kind", by_kind(rep.frame_by_kind)},
            {"frame_by_kind_busiest_pe", busiest}}},
          {"frame_hz", total > 0 ? 1.0 / total : 0.0},
          {"tasks",
           {{"scanline_tasks", rep.tasks.scanline_tasks},
            {"tile_tasks", rep.tasks.tile_tasks},
            {"scanlines_per_task", so.scanlines_per_task},
            {"tile", so.tile},
            {"scanline_tasks_taken", rep.scanline_tasks_taken},
            {"tiles_taken", rep.tiles_taken}}},
          {"bus", {{"transfers", rep.bus_transfers}, {"bytes", rep.bus_bytes}}},
          {"counter_round_trips", rep.counter_round_trips},
          {"messages", fr.sample_sends.messages},
          {"bytes", fr.sample_sends.bytes}};
}

nlohmann::json factors_json(const ShearWarpFactors& f) {
  const char* axes = "xyz";
  return {{"principal_axis", std::string(1, axes[f.principal])},
          {"image_axes", std::string{axes[f.axis_i], axes[f.axis_j]}},
          {"front_to_back", f.ascending ? "increasing" : "decreasing"},
          {"shear", f.shear},
          {"offset", f.offset},
          {"intermediate", {f.width, f.height}},
          {"step", f.step},
          {"warp", f.warp}};
}

// The distributed-memory formulation on a MIMD platform (shear_warp_mimd.hpp).
nlohmann::json run_distributed(const std::string& file, const Classified& cls, const Vec3& view,
                               const ShearWarpOptions& o, Image& img) {
  if (o.rle || !o.clip_depth || o.premultiplied || !o.opacity_correction)
    throw InputError("shear-warp --platform: the parallel program takes pwsim's choices only (no --rle, "
                     "--premultiplied, --no-opacity-correction or --no-depth-clip)");
  Simulation sim(file);
  if (!sim.mimd())
    throw InputError("shear-warp --platform " + file + ": a MIMD platform is needed (the parallel "
                     "shear-warp is an actor program per PE)");
  FrameOptions fo;
  fo.early_termination = o.termination;
  MimdReport rep;
  const FrameResult fr = render_shear_warp_mimd(sim, cls, view, fo, &rep);
  img = fr.image;
  return {{"file", file},
          {"pes", sim.mimd_machine().pe_count()},
          {"time_s",
           {{"rotation", fr.rotation_s}, {"compositing", fr.compositing_s}, {"total", fr.rotation_s + fr.compositing_s}}},
          {"messages", fr.sample_sends.messages},
          {"bytes", fr.sample_sends.bytes},
          {"busy_max_s", rep.busy_max_s},
          {"busy_mean_s", rep.busy_mean_s}};
}

// The machine's part of the report: Lacroute's shared-memory formulation
// on a bus platform, the distributed one on another, none without one.
nlohmann::json run_on_platform(const ShearWarpArgs& a, const Classified& cls, const Vec3& view,
                               const ShearWarpOptions& o, Image& img) {
  nlohmann::json machine;
  if (!a.platform.empty() && PlatformSpec::load(a.platform).bus()) {
    Simulation sim(a.platform);
    machine = run_smp(sim, a.platform, cls, view, o, a, img);
  }
  if (machine.is_null() && (a.scanlines_per_task != 1 || a.tile != 32))
    throw InputError("shear-warp: --scanlines-per-task and --tile act only on a bus platform (--platform "
                     "platforms/challenge-16.xml)");
  if (!a.platform.empty() && machine.is_null())
    machine = run_distributed(a.platform, cls, view, o, img);
  return machine;
}

ShearWarpOptions options_of(const ShearWarpArgs& a) {
  ShearWarpOptions o;
  o.rle = a.rle;
  o.termination = a.termination;
  o.premultiplied = a.premultiplied;
  o.opacity_correction = !a.no_correction;
  o.clip_depth = !a.no_clip;
  return o;
}

nlohmann::json report_json(const Scene& sc, const Classified& cls, const ShearWarpFactors& f, const ShearWarpOptions& o,
                           const ShearWarpStats& st, const Image& img, const nlohmann::json& machine) {
  return {{"pwsim_version", version()},
          {"volume", {{"source", sc.volume_source}, {"dims", cls.dims}}},
          {"view_deg", sc.view_deg},
          {"factors", factors_json(f)},
          {"options",
           {{"rle", o.rle},
            {"early_termination", o.termination},
            {"opacity_correction", o.opacity_correction},
            {"resampling", o.premultiplied ? "premultiplied" : "separate"},
            {"clip_depth", o.clip_depth}}},
          {"work",
           {{"samples", st.samples},
            {"skipped_by_rle", st.skipped_by_rle},
            {"skipped_by_termination", st.terminated},
            {"warp_pixels", st.warp_pixels}}},
          {"image", {{"width", img.width()}, {"height", img.height()}, {"float_digest", image_digest(img)}}},
          {"wall_s", st.wall_s},
          {"machine", machine},
          {"command_line", command_line()}};
}

void print_summary(const ShearWarpArgs& a, const Scene& sc, const ShearWarpFactors& f, const ShearWarpStats& st,
                   const nlohmann::json& out) {
  const nlohmann::json& machine = out["machine"];
  const Vec3& v = sc.view_deg;
  std::printf("pwsim %s shear-warp: %s, view %g,%g,%g: principal axis %c, intermediate %ux%u, %llu samples "
              "(%llu skipped by RLE, %llu by termination)\n",
              version(), sc.volume_source.c_str(), v[0], v[1], v[2], "xyz"[f.principal], f.width, f.height,
              static_cast<unsigned long long>(st.samples), static_cast<unsigned long long>(st.skipped_by_rle),
              static_cast<unsigned long long>(st.terminated));
  if (!machine.is_null())
    std::printf("  on %s (%u PEs): rotation %.6f s, compositing %.6f s, total %.6f s; %llu messages, %llu bytes\n",
                a.platform.c_str(), machine["pes"].get<uint32_t>(), machine["time_s"]["rotation"].get<double>(),
                machine["time_s"]["compositing"].get<double>(), machine["time_s"]["total"].get<double>(),
                static_cast<unsigned long long>(machine["messages"].get<uint64_t>()),
                static_cast<unsigned long long>(machine["bytes"].get<uint64_t>()));
  if (machine.contains("frame_hz"))
    std::printf("  %.2f Hz; %llu scanline tasks, %llu warp tiles; bus %llu transfers, %llu bytes\n",
                machine["frame_hz"].get<double>(),
                static_cast<unsigned long long>(machine["tasks"]["scanline_tasks"].get<uint64_t>()),
                static_cast<unsigned long long>(machine["tasks"]["tile_tasks"].get<uint64_t>()),
                static_cast<unsigned long long>(machine["bus"]["transfers"].get<uint64_t>()),
                static_cast<unsigned long long>(machine["bus"]["bytes"].get<uint64_t>()));
  if (!a.no_reference)
    std::printf("  vs ray caster: RMSE(8-bit) %.4f, PSNR %.1f dB\n", out["image"]["rmse_vs_reference"].get<double>(),
                out["image"]["psnr_db_vs_reference"].get<double>());
}

int run(const ShearWarpArgs& a) {
  Scene sc = load_scene(a.scene, a.sets);
  if (!a.volume.empty())
    sc.volume_source = a.volume;
  if (sc.volume_source.empty())
    throw InputError("shear-warp: give --scene FILE or --volume NAME (or --set volume.source=NAME)");
  if (!a.view.empty())
    sc.view_deg = parse_view(a.view, "--view");
  if (!a.image.empty())
    check_image_name(a.image);
  check_writable(a.json);
  const Volume vol = load_scene_volume(sc);
  const Classified cls = classify(vol, sc.opacity, sc.intensity, sc.shading);
  const ShearWarpOptions o = options_of(a);
  ShearWarpStats st;
  Image img = shear_warp(cls, sc.view_deg, o, &st);
  const nlohmann::json machine = run_on_platform(a, cls, sc.view_deg, o, img);
  const ShearWarpFactors f = shear_warp_factors(cls.dims, sc.view_deg);
  nlohmann::json out = report_json(sc, cls, f, o, st, img, machine);
  if (!a.no_reference) {
    const Image ref = raycast(cls, sc.view_deg, filter_name(sc.render.filter));
    const ImageComparison cmp = compare_images(img, ref);
    out["image"]["rmse_vs_reference"] = cmp.rmse_8bit;
    out["image"]["psnr_db_vs_reference"] = std::isfinite(cmp.psnr_8bit_db) ? cmp.psnr_8bit_db : 999.0;
    out["image"]["max_abs_diff_vs_reference"] = cmp.max_abs_diff_float;
  }
  if (!a.image.empty()) {
    write_image(img, a.image);
    out["image"]["file"] = a.image;
  }
  if (!a.json.empty())
    write_file_atomically(a.json, out.dump(2) + "\n");
  print_summary(a, sc, f, st, out);
  return exit_after_outputs(0);
}

} // namespace

Runner add_shear_warp(CLI::App& app) {
  auto a = std::make_shared<ShearWarpArgs>();
  app.add_option("--scene", a->scene, "scene file (TOML)");
  app.add_option("--volume", a->volume, "volume: a built-in (box64, brain64, brainsmall64, ...) or a file; overrides the scene");
  app.add_option("--view", a->view, "view rotation RX,RY,RZ in degrees; overrides the scene");
  app.add_option("--set", a->sets, "SECTION.KEY=VALUE: one scene value, as in the file (repeatable)");
  app.add_option("--platform", a->platform,
                 "a MIMD platform: run the parallel shear-warp on it (slabs, binary-tree compositing; on a bus "
                 "platform, Lacroute's shared-memory scanline tasks and warp tiles) and report its simulated time");
  app.add_option("--scanlines-per-task", a->scanlines_per_task,
                 "on a bus platform: intermediate-image scanlines a task (default 1)")
      ->check(CLI::Range(1u, 65536u));
  app.add_option("--tile", a->tile, "on a bus platform: the warp's tiles, TILE x TILE screen pixels (default 32)")
      ->check(CLI::Range(1u, 65536u));
  app.add_option("--image", a->image, "write the image: PNG (8-bit), or .exr / .tif (float C and A)");
  app.add_option("--json", a->json, "write the factorisation, the work and the comparison as JSON");
  app.add_flag("--rle", a->rle, "skip samples whose four voxels are all transparent (run-length coded slices; "
                                "the image is the same bit for bit)");
  app.add_option("--early-termination", a->termination,
                 "stop a pixel's compositing once its opacity reaches this (1: off)")
      ->check(finite_number(0, true, 1));
  app.add_flag("--premultiplied", a->premultiplied,
               "VolPack's resampling: each voxel's corrected opacity and opacity-weighted intensity interpolated, "
               "instead of opacity and intensity each");
  app.add_flag("--no-opacity-correction", a->no_correction,
               "composite the slices' opacities uncorrected for their spacing along the ray");
  app.add_flag("--no-depth-clip", a->no_clip,
               "composite every slice (VolPack's choice), not only the screen-space lattice's depths as the ray "
               "caster does");
  app.add_flag("--no-reference", a->no_reference, "do not compare with the ray caster");
  return [a] { return run(*a); };
}

} // namespace pwsim::cli
