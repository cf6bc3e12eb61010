#include "render.hpp"

#include <chrono>
#include <cmath>
#include <numeric>

#include "errors.hpp"
#include "layout.hpp"
#include "raycast.hpp"
#include "mimd_render.hpp"
#include "octree_variants.hpp"
#include "variants.hpp"
#include "machine_kernels.hpp"
#include "variant0.hpp"

namespace pwsim {

const std::vector<std::string>& available_variants() {
  static const std::vector<std::string> v{"0",
                                          "1",
                                          "2",
                                          "3",
                                          "4",
                                          "5",
                                          "dynamic",
                                          "precomposite",
                                          "precomposite-1",
                                          "precomposite-2",
                                          "precomposite-3",
                                          "precomposite-4",
                                          "precomposite-5",
                                          "precomposite-dynamic"};
  return v;
}

Volume load_scene_volume(const Scene& s) {
  if (is_builtin_volume(s.volume_source))
    return make_builtin_volume(s.volume_source);
  return load_volume_file(s.volume_source, s.raw);
}

namespace {

nlohmann::json counters_json(const OpCounters& c) {
  return {{"ops", c.ops},       {"messages", c.messages},     {"bytes", c.bytes},
          {"passes", c.passes}, {"collisions", c.collisions}, {"hop_transfers", c.hop_transfers},
          {"simulated_s", c.simulated_s}};
}

// JSON has no infinity: identical images report 999 dB (documented in the README).
double finite_or_null_guard(double x) { return std::isfinite(x) ? x : 999.0; }

nlohmann::json octree_json(const OctreeVariant& v) {
  return {{"condensation", v.condensation == Condensation::none        ? "none"
                           : v.condensation == Condensation::one_level ? "1 level"
                                                                       : "full"},
          {"empty_removed", v.remove_empty},
          {"balancing", v.balancing == Balancing::none           ? "none"
                        : v.balancing == Balancing::static_slack ? "static"
                                                                 : "dynamic"}};
}

void mimd_report_json(nlohmann::json& j, const MimdMachine& m, const FrameResult& fr, const MimdReport& mr,
                      const std::optional<OctreeVariant>& variant, const MimdOptions& mo) {
  uint64_t msgs = 0, bytes = 0, hop_bytes = 0;
  nlohmann::json per_op = nlohmann::json::object();
  for (const auto& [label, c] : m.stats().per_op()) {
    per_op[label] = counters_json(c);
    msgs += c.messages;
    bytes += c.bytes;
    hop_bytes += c.hop_transfers;
  }
  const auto& before = mr.nodes.nodes_per_pe_before;
  const uint64_t total = variant ? std::accumulate(before.begin(), before.end(), uint64_t{0}) : mr.items_total;
  const auto largest = [](const std::vector<uint32_t>& v) { return v.empty() ? 0u : *std::max_element(v.begin(), v.end()); };
  const uint32_t max_after = largest(mr.items_done);
  const uint32_t max_before = before.empty() ? max_after : largest(before); // variant 0: nothing moves
  j["nodes"] = {{"total", total}, {"max_per_pe", max_after}, {"max_per_pe_before_balancing", max_before}};
  if (variant)
    j["octree"] = octree_json(*variant);
  j["nodes_per_pe"] = {{"before_balancing", before}, {"after_balancing", mr.items_done}};
  j["time_s"] = {{"rotation", fr.rotation_s},
                 {"compositing", fr.compositing_s},
                 {"total", fr.rotation_s + fr.compositing_s},
                 {"load_balancing", mr.static_balance_s},
                 {"preprocessing", fr.preprocessing_s}};
  // No global router on a MIMD machine: "router" counts the network's messages
  // (the key is kept for the report format); collisions are not a notion
  // of max-min sharing.
  j["router"] = {{"messages", msgs},
                 {"collisions", 0},
                 {"sample_sends", mr.sample_messages},
                 {"neighbour_fetches", mr.remote_fetches}};
  j["xnet"] = {{"messages", 0}};
  j["network"] = {{"kind", m.spec().fat_tree()
                               ? "fat tree (SimGrid FAT_TREE cluster, up to the nearest common switch and down, max-min sharing)"
                               : "3-D torus (SimGrid TORUS cluster, dimension-order routing, max-min sharing)"},
                  {"messages", msgs},
                  {"bytes", bytes},
                  {"message_hops", hop_bytes},
                  {"sample_messages", mr.sample_messages},
                  {"sample_bytes", mr.sample_bytes},
                  {"sample_records", mr.sample_records},
                  {"halo_messages", mr.halo_messages},
                  {"halo_bytes", mr.halo_bytes}};
  j["operations"] = per_op;
  j["memory"] = {{"pe_bytes_used", fr.pe_memory_bytes}, {"pe_bytes", m.spec().integer("pe_memory_bytes")}};
  const bool dynamic = variant && variant->balancing == Balancing::dynamic;
  j["load_balancing"] = {{"nodes_moved", mr.nodes_moved + mr.items_stolen},
                         {"bytes", mr.balance_bytes + mr.steal_bytes},
                         {"transfers", mr.balance_messages + mr.steals},
                         {"time_s", dynamic ? 0.0 : mr.static_balance_s},
                         {"in_frame", dynamic},
                         {"steals", mr.steals},
                         {"failed_probes", mr.failed_probes},
                         {"items_stolen", mr.items_stolen},
                         {"seed", mr.seed}};
  j["precompositing"] = {{"sends", mr.sample_messages}, {"sends_without", mr.sample_messages}};
  j["mimd"] = {{"options", {{"flush_records", mo.flush_records},
                            {"own_chunk", mo.own_chunk},
                            {"steal_chunk", mo.steal_chunk},
                            {"steal_attempts", mo.steal_attempts},
                            {"balance_by", mo.balance_by_work ? "work" : "nodes"}}},
               {"rotation_busy_max_s", mr.busy_max_s},
               {"rotation_busy_mean_s", mr.busy_mean_s},
               {"rotation_imbalance", mr.busy_mean_s > 0 ? mr.busy_max_s / mr.busy_mean_s : 1.0},
               {"rotation_done_first_s", mr.done_min_s},
               {"rotation_done_last_s", mr.done_max_s},
               {"pes_per_node", m.pes_per_node()},
               {"seed", mr.seed}};
}

} // namespace

RenderOutcome render(Simulation& sim, const RenderRequest& req) {
  const auto wall0 = std::chrono::steady_clock::now();
  const Scene& sc = req.scene;
  if (std::find(available_variants().begin(), available_variants().end(), req.variant) == available_variants().end())
    throw InputError("variant '" + req.variant + "' is not implemented in this build (available: 0-5, dynamic, precomposite, precomposite-1 .. precomposite-5, precomposite-dynamic)");

  Volume loaded;
  if (!req.volume)
    loaded = load_scene_volume(sc);
  const Volume& vol = req.volume ? *req.volume : loaded;
  const bool mimd = sim.mimd();
  const Layout layout = mimd ? make_mimd_layout(sim.spec(), vol.dims) : make_layout(grid_of(sim.machine().topology()), vol.dims);
  const Classified cls = classify(vol, sc.opacity, sc.intensity, sc.shading);

  FrameOptions fo;
  fo.filter = sc.filter;
  fo.halo = sc.halo;
  fo.schedule = sc.schedule;
  fo.early_termination = sc.early_termination;
  // "precomposite" is variant 0 with pre-compositing; "precomposite-N" is
  // variant N with it.
  std::string base_variant = req.variant;
  if (req.variant == "precomposite") {
    fo.precomposite = true;
    base_variant = "0";
  } else if (req.variant.rfind("precomposite-", 0) == 0) {
    fo.precomposite = true;
    base_variant = req.variant.substr(13);
  }
  fo.shading = sc.shading.has_value();
  fo.lights = sc.shading ? static_cast<uint32_t>(sc.shading->lights.size()) : 0;
  FrameResult fr;
  OctreeReport orep;
  const auto octree_variant = find_octree_variant(base_variant);
  if (octree_variant && layout.padded())
    throw InputError("variant " + req.variant + " needs volume dims divisible by the machine's " +
                     std::to_string(layout.blocks[0]) + "x" + std::to_string(layout.blocks[1]) + "x" +
                     std::to_string(layout.blocks[2]) + " blocks (the octrees are per full block); variant 0 and "
                     "precomposite take any dims");
  RenderOutcome out;
  nlohmann::json& j = out.report;
  const auto common = [&] {
    j["pwsim_version"] = "0.1.0";
    j["platform"] = {{"file", sim.spec().file()},
                     {"pes", sim.spec().integer("pe_count")},
                     {"machine", sim.spec().text("machine")},
                     {"model", mimd ? "mimd" : "simd"}};
    j["volume"] = {{"source", vol.source}, {"dims", vol.dims}, {"resampling", vol.resampling}};
    j["scene"] = sc.file;
    j["variant"] = req.variant;
    j["view_deg"] = sc.view_deg;
    j["threshold"] = sc.threshold;
    j["filter"] = sc.filter;
    j["schedule"] = fr.schedule;
    j["early_termination"] = sc.early_termination;
    j["layout"] = {{"blocks", layout.blocks}, {"sub_volume", layout.sub}, {"halo", fr.halo_used}};
  };
  if (mimd) {
    MimdReport mr;
    fr = render_mimd(sim, layout, vol, cls, sc.view_deg, fo, octree_variant, sc.threshold, req.mimd, &mr);
    out.image = fr.image;
    common();
    j["fidelity"] = "mimd (one actor per PE)";
    mimd_report_json(j, sim.mimd_machine(), fr, mr, octree_variant, req.mimd);
  } else {
  sim.run([&](Machine& m) {
    m.set_fidelity(req.fidelity);
    m.stats().clear(); // the report counts this run only
    if (octree_variant)
      fr = render_octree_variant(m, layout, vol, cls, sc.view_deg, fo, *octree_variant, sc.threshold,
                                 BalanceOptions{sc.slack, sc.dynamic_nodes}, &orep);
    else
      fr = render_variant0(m, layout, cls, sc.view_deg, fo);
  });
  const Machine& m = sim.machine();

  out.image = fr.image;
  common();
  j["fidelity"] = std::string(fidelity_name(req.fidelity));
  if (octree_variant) {
    j["nodes"] = {{"total", orep.nodes_total},
                  {"max_per_pe", orep.max_per_pe_after},
                  {"max_per_pe_before_balancing", orep.max_per_pe_before},
                  {"largest_node_voxels", orep.largest_node_voxels},
                  {"octree_bytes_max_per_pe", orep.octree_bytes_max}};
    j["octree"] = octree_json(*octree_variant);
    j["octree"]["slack"] = sc.slack;
    j["octree"]["dynamic_nodes"] = sc.dynamic_nodes;
    j["nodes_per_pe"] = {{"before_balancing", orep.nodes_per_pe_before}, {"after_balancing", orep.nodes_per_pe_after}};
  } else {
    j["nodes"] = {{"total", vol.size()},
                  {"max_per_pe", layout.voxels_per_pe()},
                  {"max_per_pe_before_balancing", layout.voxels_per_pe()}};
  }
  j["time_s"] = {{"rotation", fr.rotation_s},
                 {"compositing", fr.compositing_s},
                 {"total", fr.rotation_s + fr.compositing_s},
                 {"load_balancing", octree_variant && octree_variant->balancing == Balancing::static_slack
                                        ? orep.balance.time_s
                                        : 0.0},
                 {"preprocessing", fr.preprocessing_s}};
  uint64_t xnet_msgs = 0, router_msgs = 0, router_coll = 0, router_passes = 0;
  nlohmann::json per_op = nlohmann::json::object();
  for (const auto& [label, c] : m.stats().per_op()) {
    per_op[label] = counters_json(c);
    if (label.rfind("halo_x", 0) == 0 || label.rfind("halo_y", 0) == 0 || label.rfind("lb_dynamic", 0) == 0)
      xnet_msgs += c.messages;
    else {
      router_msgs += c.messages;
      router_coll += c.collisions;
      router_passes += c.passes;
    }
  }
  j["router"] = {{"messages", router_msgs},
                 {"collisions", router_coll},
                 {"passes", router_passes},
                 {"sample_sends", fr.sample_sends.messages},
                 {"sample_send_passes", fr.sample_sends.passes},
                 {"sample_send_conflict_free_passes", fr.ideal_send_passes},
                 {"congestion", fr.congestion},
                 {"step_destination_conflicts", fr.step_destination_conflicts},
                 {"neighbour_fetches", fr.remote_fetches}};
  j["xnet"] = {{"messages", xnet_msgs}};
  j["operations"] = per_op;
  j["assignment"] = {{"paired_voxels", fr.paired_voxels}};
  j["memory"] = {{"pe_bytes_used", fr.pe_memory_bytes}, {"pe_bytes", sim.spec().integer("pe_memory_bytes")}};
  j["load_balancing"] = {{"nodes_moved", orep.balance.nodes_moved},
                         {"bytes", orep.balance.bytes},
                         {"transfers", orep.balance.transfers},
                         {"iterations", orep.balance.iterations},
                         {"collisions", orep.balance.collisions},
                         {"time_s", orep.balance.time_s},
                         {"in_frame", octree_variant && octree_variant->balancing == Balancing::dynamic}};
  if (fr.precomposited) {
    const auto& pc = fr.precomposite;
    j["precompositing"] = {{"sends", pc.sends},
                           {"sends_without", pc.sends_without},
                           {"pieces_max", pc.max_pieces},
                           {"pieces_mean", pc.mean_pieces},
                           {"max_sends_per_pe", pc.max_sends_per_pe},
                           {"max_sends_without_per_pe", pc.max_sends_without_per_pe},
                           {"worst_pe", pc.worst_pe},
                           {"worst_pe_saved", pc.worst_saved},
                           {"worst_pe_formula_n3_minus_m_n2", pc.worst_formula},
                           {"local_compositing_s", pc.local_compositing_s},
                           {"merge_s", pc.merge_s},
                           {"geometric_zeros_not_sent", fr.precomposite_geometric_zeros},
                           {"per_pe", {{"pieces", pc.pieces_per_pe},
                                       {"sends", pc.sends_per_pe},
                                       {"sends_without", pc.sends_without_per_pe}}}};
  } else {
    j["precompositing"] = {{"sends", fr.sample_sends.messages}, {"sends_without", fr.sample_sends.messages}};
  }
  }
  nlohmann::json skipped = nlohmann::json::array();
  if (!sc.shading)
    skipped.push_back({{"stage", "gradients and shading"}, {"why", "the scene has no [shading] section"}});
  if (!octree_variant) {
    skipped.push_back({{"stage", "linear octree"}, {"why", "variant 0 samples every voxel"}});
    skipped.push_back({{"stage", "empty-space removal"}, {"why", "variant 0 has no octree (threshold is unused)"}});
    skipped.push_back({{"stage", "load balancing"}, {"why", "variant 0 has one voxel per virtual processor"}});
  } else {
    if (!octree_variant->remove_empty)
      skipped.push_back({{"stage", "empty-space removal"}, {"why", "variant " + req.variant + " keeps empty nodes"}});
    if (octree_variant->balancing == Balancing::none)
      skipped.push_back({{"stage", "load balancing"}, {"why", "variant " + req.variant + " does not balance"}});
  }
  if (!req.compare_with_raycaster)
    skipped.push_back({{"stage", "reference ray caster"}, {"why", "--no-reference"}});
  j["skipped_stages"] = skipped;

  nlohmann::json img = {{"width", out.image.width()}, {"height", out.image.height()}};
  if (req.compare_with_raycaster) {
    RaycastStats rs;
    out.reference = raycast(cls, sc.view_deg, sc.filter, &rs, sc.early_termination);
    const ImageComparison cmp = compare_images(out.image, out.reference);
    img["rmse_vs_reference"] = cmp.rmse_8bit;
    img["psnr_db_vs_reference"] = finite_or_null_guard(cmp.psnr_8bit_db);
    img["max_abs_diff_float_vs_reference"] = cmp.max_abs_diff_float;
    img["rmse_float_vs_reference"] = cmp.rmse_float;
    img["reference"] = "sequential ray caster (algorithms/raycast.cpp), 8-bit RMSE and PSNR by OpenImageIO compare";
    j["raycaster"] = {{"samples", rs.samples}, {"wall_s", rs.wall_s}, {"samples_per_s", rs.samples_per_s}};
  }
  j["image"] = img;
  j["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

} // namespace pwsim
