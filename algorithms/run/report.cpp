#include "report.hpp"

#include <cmath>

#include "build_info.hpp"

namespace pwsim {

namespace {

using json = nlohmann::json;

json counters_json(const OpCounters& c) {
  return {{"ops", c.ops},       {"messages", c.messages},     {"bytes", c.bytes},
          {"passes", c.passes}, {"collisions", c.collisions}, {"hop_transfers", c.hop_transfers},
          {"simulated_s", c.simulated_s}};
}

// JSON has no infinity: identical images report a PSNR of 999 dB
// (documented in the README).
double psnr_for_json(double db) { return std::isfinite(db) ? db : 999.0; }

void header_section(json& j, const RunResult& r) {
  const Scene& sc = r.scene;
  j["pwsim_version"] = pwsim_version();
  j["platform"] = {{"file", r.platform.file},
                   {"pes", r.platform.pes},
                   {"machine", r.platform.machine},
                   {"model", r.platform.mimd ? "mimd" : "simd"}};
  j["volume"] = {{"source", r.volume_source}, {"dims", r.volume_dims}, {"resampling", r.volume_resampling}};
  j["scene"] = sc.file;
  j["variant"] = r.variant->name;
  j["view_deg"] = sc.view_deg;
  j["threshold"] = sc.threshold;
  const RenderSettings& rs = sc.render;
  const Filter f = rs.filter;
  j["filter"] = filter_name(f);
  // What one sample costs: the filter's taps, the shading it carries
  // ("table": a look-up per tap), its cycles on this platform.
  j["resampling"] = {{"filter", filter_name(f)},
                     {"taps", tap_count(f)},
                     {"shading", sc.shading ? sc.shading->mode : std::string("none")},
                     {"cycles_per_sample", r.sample_cycles}};
  if (sc.shading && sc.shading->table())
    j["resampling"]["shading_table"] = {{"normal_bits", sc.shading->normal_bits},
                                        {"entries", sc.shading->table_entries()}};
  j["schedule"] = r.frame.schedule;
  j["early_termination"] = rs.early_termination;
  j["node_sampling"] = node_sampling_name(rs.node_sampling);
  j["node_order"] = node_order_name(rs.node_order);
  j["surrounding_voxels"] = surrounding_voxels_name(rs.surrounding_voxels);
  j["layout"] = {{"blocks", r.layout.blocks}, {"sub_volume", r.layout.sub}, {"halo", r.frame.halo_used}};
  j["fidelity"] = r.platform.mimd ? std::string("mimd (one actor per PE)") : std::string(fidelity_name(r.fidelity));
}

void exact_section(json& j, const OctreeReport& o);

void nodes_section(json& j, const RunResult& r) {
  j["nodes"] = {{"total", r.nodes_total()},
                {"max_per_pe", r.max_nodes_per_pe()},
                {"max_per_pe_before_balancing", r.max_nodes_per_pe_before()}};
  if (r.octree_variant()) {
    const OctreeVariant& v = *r.variant->octree;
    j["octree"] = {{"condensation", condensation_name(v.condensation)},
                   {"empty_removed", v.remove_empty},
                   {"balancing", balancing_name(v.balancing)}};
  }
  if (r.platform.mimd) {
    j["nodes_per_pe"] = {{"before_balancing", r.nodes_per_pe_before()}, {"after_balancing", r.nodes_per_pe_after()}};
    exact_section(j, r.mimd.nodes);
    return;
  }
  if (!r.octree_variant())
    return;
  j["nodes"]["largest_node_voxels"] = r.octree.largest_node_voxels;
  j["nodes"]["octree_bytes_max_per_pe"] = r.octree.octree_bytes_max;
  j["octree"]["slack"] = r.scene.render.slack;
  j["octree"]["dynamic_nodes"] = r.scene.render.dynamic_nodes;
  j["nodes_per_pe"] = {{"before_balancing", r.nodes_per_pe_before()}, {"after_balancing", r.nodes_per_pe_after()}};
  exact_section(j, r.octree);
}

void exact_section(json& j, const OctreeReport& o) {
  if (!o.exact)
    return;
  const ExactSamplingReport& ex = o.exact_sampling;
  j["nodes"]["total_threshold_rule"] = ex.nodes_threshold_rule;
  j["exact_sampling"] = {{"points_without_interpolation", ex.points_without_interpolation},
                         {"points_interpolated", ex.points_interpolated},
                         {"points_fetching", ex.points_fetching},
                         {"voxels_fetched", ex.voxels_fetched},
                         {"fetch_operations", ex.fetch_operations},
                         {"fetch_s", ex.fetch_s},
                         {"epsilon", ex.epsilon},
                         {"c_s", ex.c_s},
                         {"paper_estimate_4_epsilon_c_s", ex.estimate_4_epsilon_c_s}};
}

void time_section(json& j, const RunResult& r) {
  // Static balancing is set-up, reported apart; dynamic balancing is in the frame.
  const double apart = r.platform.mimd ? r.mimd.static_balance_s
                       : r.balancing() == Balancing::static_slack ? r.octree.balance.time_s
                                                                  : 0.0;
  j["time_s"] = {{phase::rotation, r.frame.rotation_s},
                 {phase::compositing, r.frame.compositing_s},
                 {"total", r.total_s()},
                 {phase::load_balancing, apart},
                 {phase::preprocessing, r.frame.preprocessing_s}};
}

json operations_json(const RunResult& r) {
  json per_op = json::object();
  for (const auto& [label, c] : r.per_op)
    per_op[label] = counters_json(c);
  return per_op;
}

void simd_traffic_section(json& j, const RunResult& r) {
  const FrameResult& f = r.frame;
  j["router"] = {{"messages", r.traffic.router_messages},
                 {"collisions", r.traffic.router_collisions},
                 {"passes", r.traffic.router_passes},
                 {"sample_sends", f.sample_sends.messages},
                 {"sample_send_passes", f.sample_sends.passes},
                 {"sample_send_conflict_free_passes", f.ideal_send_passes},
                 {"congestion", f.congestion},
                 {"step_destination_conflicts", f.step_destination_conflicts},
                 {"neighbour_fetches", f.remote_fetches}};
  j["xnet"] = {{"messages", r.traffic.xnet_messages}};
  j["operations"] = operations_json(r);
  j["assignment"] = {{"paired_voxels", f.paired_voxels}};
}

void mimd_traffic_section(json& j, const RunResult& r) {
  const MimdReport& m = r.mimd;
  j["router"] = {{"messages", 0}, {"collisions", 0}}; // no global router on a MIMD machine
  j["xnet"] = {{"messages", 0}};
  j["network"] = {{"kind", r.platform.fat_tree ? "fat tree (SimGrid FAT_TREE cluster, up to the nearest common "
                                                 "switch and down, max-min sharing)"
                                               : "3-D torus (SimGrid TORUS cluster, dimension-order routing, "
                                                 "max-min sharing)"},
                  {"messages", r.traffic.network_messages},
                  {"bytes", r.traffic.network_bytes},
                  {"message_hops", r.traffic.network_message_hops},
                  {"sample_messages", m.sample_messages},
                  {"sample_bytes", m.sample_bytes},
                  {"sample_records", m.sample_records},
                  {"neighbour_fetches", m.remote_fetches},
                  {"halo_messages", m.halo_messages},
                  {"halo_bytes", m.halo_bytes}};
  j["operations"] = operations_json(r);
}

void memory_section(json& j, const RunResult& r) {
  j["memory"] = {{"pe_bytes_used", r.frame.pe_memory_bytes}, {"pe_bytes", r.platform.pe_memory_bytes}};
}

void balancing_section(json& j, const RunResult& r) {
  const bool dynamic = r.balancing() == Balancing::dynamic;
  j["load_balancing"] = {{"nodes_moved", r.balancing_nodes_moved()},
                         {"bytes", r.balancing_bytes()},
                         {"transfers", r.balancing_transfers()},
                         {"time_s", r.balancing_s()},
                         {"in_frame", dynamic}};
  if (r.platform.mimd) {
    j["load_balancing"].update({{"steals", r.mimd.steals},
                                {"failed_probes", r.mimd.failed_probes},
                                {"items_stolen", r.mimd.items_stolen},
                                {"seed", r.mimd.seed}});
    return;
  }
  j["load_balancing"].update({{"iterations", r.octree.balance.iterations},
                              {"collisions", r.octree.balance.collisions},
                              {"balance_by", r.octree.balance.by_work ? "work" : "nodes"}});
}

void precompositing_section(json& j, const RunResult& r) {
  if (r.platform.mimd) {
    j["precompositing"] = {{"sends", r.mimd.sample_messages}, {"sends_without", r.mimd.sample_messages}};
    return;
  }
  if (!r.frame.precomposited) {
    j["precompositing"] = {{"sends", r.frame.sample_sends.messages}, {"sends_without", r.frame.sample_sends.messages}};
    return;
  }
  const PrecompositeReport& pc = r.frame.precomposite;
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
                         {"geometric_zeros_not_sent", r.frame.precomposite_geometric_zeros},
                         {"per_pe", {{"pieces", pc.pieces_per_pe},
                                     {"sends", pc.sends_per_pe},
                                     {"sends_without", pc.sends_without_per_pe}}}};
}

void mimd_section(json& j, const RunResult& r) {
  const MimdReport& m = r.mimd;
  const MimdOptions& o = r.mimd_options;
  j["mimd"] = {{"options", {{"flush_records", o.flush_records},
                            {"own_chunk", o.own_chunk},
                            {"steal_chunk", o.steal_chunk},
                            {"steal_attempts", o.steal_attempts},
                            {"balance_by", o.balance_by_work ? "work" : "nodes"}}},
               {"rotation_busy_max_s", m.busy_max_s},
               {"rotation_busy_mean_s", m.busy_mean_s},
               {"rotation_imbalance", m.busy_mean_s > 0 ? m.busy_max_s / m.busy_mean_s : 1.0},
               {"rotation_done_first_s", m.done_min_s},
               {"rotation_done_last_s", m.done_max_s},
               {"pes_per_node", r.platform.pes_per_node},
               {"seed", m.seed}};
}

// What the run did not compute, and why (a run does only the work its scene needs).
void skipped_section(json& j, const RunResult& r) {
  json skipped = json::array();
  const auto skip = [&](const std::string& stage, const std::string& why) {
    skipped.push_back({{"stage", stage}, {"why", why}});
  };
  const std::string& name = r.variant->name;
  if (!r.scene.shading)
    skip("gradients and shading", "the scene has no [shading] section");
  if (!r.octree_variant()) {
    skip("linear octree", "variant 0 samples every voxel");
    skip("empty-space removal", "variant 0 has no octree (threshold is unused)");
    skip("load balancing", "variant 0 has one voxel per virtual processor");
  } else {
    if (!r.variant->octree->remove_empty)
      skip("empty-space removal", "variant " + name + " keeps empty nodes");
    if (r.balancing() == Balancing::none)
      skip("load balancing", "variant " + name + " does not balance");
  }
  if (!r.check)
    skip("reference ray caster", "--no-reference");
  j["skipped_stages"] = skipped;
}

void image_section(json& j, const RunResult& r) {
  json img = {{"width", r.image.width()}, {"height", r.image.height()}, {"float_digest", image_digest(r.image)}};
  if (r.check) {
    const ImageComparison& cmp = r.check->vs_reference;
    img["rmse_vs_reference"] = cmp.rmse_8bit;
    img["psnr_db_vs_reference"] = psnr_for_json(cmp.psnr_8bit_db);
    img["max_abs_diff_float_vs_reference"] = cmp.max_abs_diff_float;
    img["rmse_float_vs_reference"] = cmp.rmse_float;
    img["reference"] = "sequential ray caster (algorithms/core/raycast.cpp); RMSE and PSNR of the 8-bit C values (core/image.cpp compare_images)";
    const RaycastStats& rs = r.check->raycaster;
    j["raycaster"] = {{"samples", rs.samples}, {"wall_s", rs.wall_s}, {"samples_per_s", rs.samples_per_s}};
  }
  j["image"] = img;
}

json platform_params_json(const PlatformFacts& p) {
  json clusters = json::object();
  for (const ClusterSpec& c : p.clusters)
    clusters[c.id] = {{"hosts", c.count},          {"prefix", c.prefix},
                      {"speed_flops", c.speed_flops}, {"bw_Bps", c.bw_Bps},
                      {"lat_s", c.lat_s},           {"sharing_policy", c.sharing_policy}};
  return {{"file", p.file}, {"props", p.props}, {"clusters", clusters}, {"simgrid_config", p.simgrid_config}};
}

// What is needed to run it again: the command line, the --set overrides,
// the resolved scene (every default filled in), every parameter of the
// platform, and what built this pwsim.
void rerun_section(json& j, const RunResult& r) {
  j["rerun"] = {{"command_line", r.command_line},
                {"set", r.scene.sets},
                {"machine", r.platform.machine_changes},
                {"scene", scene_json(r.scene)},
                {"platform", platform_params_json(r.platform)},
                {"pwsim_version", pwsim_version()},
                {"git_commit", pwsim_git_commit()},
                {"simgrid_version", simgrid_version()}};
}

} // namespace

nlohmann::json report_json(const RunResult& r) {
  json j;
  header_section(j, r);
  nodes_section(j, r);
  time_section(j, r);
  if (r.platform.mimd)
    mimd_traffic_section(j, r);
  else
    simd_traffic_section(j, r);
  memory_section(j, r);
  balancing_section(j, r);
  precompositing_section(j, r);
  if (r.platform.mimd)
    mimd_section(j, r);
  skipped_section(j, r);
  image_section(j, r);
  rerun_section(j, r);
  j["wall_s"] = r.wall_s;
  return j;
}

} // namespace pwsim
