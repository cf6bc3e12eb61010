#include "admission.hpp"

#include <algorithm>

#include "errors.hpp"
#include "frame.hpp"
#include "memory.hpp"
#include "octree.hpp"
#include "render.hpp"
#include "sampling.hpp"
#include "volume_io.hpp"

namespace pwsim {

void refuse_what_cannot_run(const VariantInfo& v, const Layout& L, bool mimd) {
  if (v.octree && L.padded())
    throw InputError("variant " + v.name + " needs volume dims divisible by the machine's " +
                     std::to_string(L.blocks[0]) + "x" + std::to_string(L.blocks[1]) + "x" +
                     std::to_string(L.blocks[2]) + " blocks (the octrees are per full block); variant 0 and "
                     "precomposite take any dims");
  if (mimd && !v.mimd)
    throw InputError(v.why_not_mimd);
  if (v.octree && std::max({L.sub[0], L.sub[1], L.sub[2]}) > 256)
    throw InputError("variant " + v.name + " needs sub-volumes of at most 256 voxels a side (32-bit octree codes), "
                     "but " + std::to_string(L.vol[0]) + "x" + std::to_string(L.vol[1]) + "x" +
                     std::to_string(L.vol[2]) + " on this machine gives " + std::to_string(L.sub[0]) + "x" +
                     std::to_string(L.sub[1]) + "x" + std::to_string(L.sub[2]) + "; use more PEs");
}

namespace {

// The FrameOptions fields PE memory depends on, as render.cpp's
// frame_options sets them (tests CliRender.EarlyRefusal* hold the two to
// the same words).
FrameOptions memory_options(const Scene& sc, const VariantInfo& v) {
  FrameOptions fo;
  parse_filter(sc.filter, fo.filter); // an unknown one: the frame refuses it
  fo.halo = sc.halo;
  fo.precomposite = v.precomposite;
  fo.table_shading = sc.shading && sc.shading->table();
  fo.shading_table_entries = fo.table_shading ? sc.shading->table_entries() : 0;
  return fo;
}

// What a frame needs of a PE besides its block, table, samples and
// columns, from the dims alone; `exact` false when the voxels add to it.
struct Extra {
  uint64_t bytes = 0;
  bool exact = true;
};

Extra extra_bytes(const VariantInfo& v, const FrameOptions& fo, const Layout& L, int64_t h, bool mimd) {
  const uint64_t V = L.voxels_per_pe(), shading = shading_memory(fo, L, h);
  if (mimd) // mimd_render.cpp's check_memory: the pending records
    return {V * sizeof(SampleRecord) + shading, true};
  if (!v.octree) // variant0.cpp's preprocess
    return {(fo.precomposite ? V * 12 : 0) + shading, true};
  // octree_variants.cpp's check_memory_before_rotation: every voxel a node
  // only without empty removal and condensation (variant 1).
  const bool every_voxel = !v.octree->remove_empty && v.octree->condensation == Condensation::none;
  if (!every_voxel)
    return {shading, false};
  return {V * octree_node_bytes + (fo.precomposite ? V * 12 : 0) + shading, true};
}

// What the frame's own check names it by.
std::string frame_what(const VariantInfo& v, const FrameOptions& fo, int64_t h, bool mimd) {
  if (mimd)
    return filter_and_halo(fo, h);
  if (!v.octree)
    return std::string("variant ") + (fo.precomposite ? "precomposite" : "0") + filter_and_halo(fo, h);
  return "variant " + v.octree->name + (fo.precomposite ? " with pre-compositing" : "") + filter_and_halo(fo, h);
}

void admit_memory(const PlatformSpec& spec, const Scene& scene, const VariantInfo& v, const Layout& L,
                  std::optional<bool> byte_valued) {
  const FrameOptions fo = memory_options(scene, v);
  const int64_t h = frame_halo(fo, L);
  const Extra extra = extra_bytes(v, fo, L, h, spec.mimd());
  MemoryUse use = frame_memory(L, h, byte_valued.value_or(true), extra.bytes);
  if (!byte_valued) { // the smaller of the two ways the values may be stored
    const MemoryUse as_float = frame_memory(L, h, false, extra.bytes);
    if (as_float.total() < use.total())
      use = as_float;
  }
  const auto limit = static_cast<uint64_t>(spec.integer("pe_memory_bytes"));
  if (use.total() <= limit)
    return;
  const std::string what = frame_what(v, fo, h, spec.mimd());
  const bool exact = extra.exact && byte_valued.has_value();
  const std::string note =
      exact ? "" : " (at least: " + std::string(!byte_valued ? "how the values are stored" : "the octree's nodes") +
                       " known only once the volume is read)";
  if (spec.mimd())
    check_mimd_memory(limit, spec.file(), use, what, note);
  else
    check_memory(limit, spec.file(), use, what, note);
}

} // namespace

void admit_frame(const PlatformSpec& spec, const Scene& scene, const std::string& variant) {
  const VariantInfo& v = find_variant(variant);
  const std::optional<VolumeHeader> header = peek_volume(scene.volume_source, scene.raw);
  if (!header)
    return;
  const Layout L = frame_layout(spec, header->dims);
  refuse_what_cannot_run(v, L, spec.mimd());
  admit_memory(spec, scene, v, L, header->byte_valued);
}

} // namespace pwsim
