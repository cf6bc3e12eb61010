#include "variants.hpp"

#include "errors.hpp"
#include "octree_variants.hpp"
#include "variant0.hpp"

namespace pwsim {

namespace {

FrameResult simd_every_voxel(Machine& m, const FrameInputs& in, OctreeReport*) {
  return render_variant0(m, in.layout, in.classified, in.view_deg, in.options, in.vp_plan);
}

FrameResult simd_octree(Machine& m, const FrameInputs& in, OctreeReport* octree) {
  return render_octree_variant(m, in.layout, in.volume, in.classified, in.view_deg, in.options, *in.octree,
                               in.threshold, in.balance, in.octrees, octree);
}

FrameResult mimd_program(Simulation& sim, const FrameInputs& in, MimdReport* report) {
  return render_mimd(sim, in.layout, in.volume, in.classified, in.view_deg, in.options, in.octree, in.threshold,
                     in.mimd, report);
}

OctreeVariant octree(const char* name, Condensation c, bool remove_empty, Balancing b) {
  return OctreeVariant{name, c, remove_empty, b};
}

// The base rows (the paper's Table 4.1 and its dynamic balancing).
std::vector<VariantInfo> base_rows() {
  using C = Condensation;
  using B = Balancing;
  return {
      {"0", "base permutation warping: every voxel a virtual processor, one sample and one send each", std::nullopt,
       false, simd_every_voxel, mimd_program, ""},
      {"1", "linear octree per PE, no condensation, empty voxels kept, no balancing (the octree's own overhead)",
       octree("1", C::none, false, B::none), false, simd_octree, mimd_program, ""},
      {"2", "octree condensed one level (nodes up to 2^3 voxels), empty space removed, static balancing",
       octree("2", C::one_level, true, B::static_slack), false, simd_octree, mimd_program, ""},
      {"3", "octree without condensation, empty space removed, static balancing",
       octree("3", C::none, true, B::static_slack), false, simd_octree, mimd_program, ""},
      {"4", "octree fully condensed, empty space removed, no balancing",
       octree("4", C::full, true, B::none), false, simd_octree, mimd_program, ""},
      {"5", "octree fully condensed, empty space removed, static balancing",
       octree("5", C::full, true, B::static_slack), false, simd_octree, mimd_program, ""},
      {"dynamic", "octree fully condensed, empty space removed, dynamic balancing in the frame (X-net requests on "
                  "SIMD, work stealing on MIMD)",
       octree("dynamic", C::full, true, B::dynamic), false, simd_octree, mimd_program, ""},
  };
}

// A base row's pre-compositing twin (paper, Figure 4.3).
VariantInfo precompositing_twin(const VariantInfo& base) {
  VariantInfo v = base;
  v.name = base.octree ? "precomposite-" + base.name : "precomposite";
  v.description = "variant " + base.name + " with pre-compositing: ray segments per destination PE instead of one "
                  "send per sample";
  v.precomposite = true;
  v.mimd = nullptr;
  v.why_not_mimd = "pre-compositing is a SIMD variant; on a MIMD platform every PE already sends one message per "
                   "destination (use variant 0-5 or dynamic)";
  return v;
}

std::vector<VariantInfo> make_registry() {
  std::vector<VariantInfo> rows = base_rows();
  const size_t bases = rows.size();
  for (size_t i = 0; i < bases; ++i)
    if (rows[i].simd)
      rows.push_back(precompositing_twin(rows[i]));
  return rows;
}

} // namespace

const char* condensation_name(Condensation c) {
  switch (c) {
  case Condensation::none: return "none";
  case Condensation::one_level: return "1 level";
  case Condensation::full: return "full";
  }
  return "?";
}

const char* balancing_name(Balancing b) {
  switch (b) {
  case Balancing::none: return "none";
  case Balancing::static_slack: return "static";
  case Balancing::dynamic: return "dynamic";
  }
  return "?";
}

std::string VariantInfo::machine_models() const {
  if (simd && mimd)
    return "simd, mimd";
  return simd ? "simd" : "mimd";
}

const std::vector<VariantInfo>& variant_registry() {
  static const std::vector<VariantInfo> rows = make_registry(); // immutable once built
  return rows;
}

const VariantInfo& find_variant(std::string_view name) {
  for (const auto& v : variant_registry())
    if (v.name == name)
      return v;
  throw InputError("variant '" + std::string(name) + "' is not implemented in this build (available: " +
                   variant_names() + "; see pwsim variants)");
}

std::string variant_names() {
  std::string out;
  for (const auto& v : variant_registry())
    out += (out.empty() ? "" : ", ") + v.name;
  return out;
}

} // namespace pwsim
