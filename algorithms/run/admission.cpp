#include "admission.hpp"

#include <algorithm>
#include <fstream>

#include "errors.hpp"
#include "family.hpp"
#include "frame.hpp"
#include "memory.hpp"
#include "octree.hpp"
#include "render.hpp"
#include "sampling.hpp"
#include "volume_io.hpp"

namespace pwsim {

void refuse_before_the_read(const VariantInfo& v, const Layout& L, const MachineFamily& family) {
  if (v.octree && L.padded())
    throw InputError("variant " + v.name + " needs volume dims divisible by the machine's " +
                     std::to_string(L.blocks[0]) + "x" + std::to_string(L.blocks[1]) + "x" +
                     std::to_string(L.blocks[2]) + " blocks (the octrees are per full block); variant 0 and "
                     "precomposite take any dims");
  if (!family.runs(v))
    throw InputError(family.why_not(v));
  if (v.octree && std::max({L.sub[0], L.sub[1], L.sub[2]}) > 256)
    throw InputError("variant " + v.name + " needs sub-volumes of at most 256 voxels a side (32-bit octree codes), "
                     "but " + std::to_string(L.vol[0]) + "x" + std::to_string(L.vol[1]) + "x" +
                     std::to_string(L.vol[2]) + " on this machine gives " + std::to_string(L.sub[0]) + "x" +
                     std::to_string(L.sub[1]) + "x" + std::to_string(L.sub[2]) + "; use more PEs");
}

namespace {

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
  const FrameOptions fo = frame_options(scene, v); // as the frame will have them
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

// Peak resident memory of whole runs (`/usr/bin/time -v`, --no-reference,
// view 30,20,0 or 0,0,0) on the 2-core, 24 GB machine of the project's kind:
// SIMD variant 0, box64 and box128 on mp2-4096: 68 MB and 158 MB (49 bytes a
// voxel); box512 on 65536 PEs 7.06 GB; the platform alone, 1024 x 1024
// PEs, 3.3 GB (3.3 KB a PE). precomposite box128: 194 MB (66). Octree
// variants: box128 v5 133 MB (37), brain128 v5 212 MB and brain256 v5 at
// threshold 0 1.35 GB (75-80: many nodes; the nodes need the voxels, so
// the estimate takes the most measured). MIMD (t3d-256) variant 0 box64 and
// box128: 84 MB and 289 MB (112 a voxel), variant 5 box128 150 MB.
// Rounded up so the estimate stays above what was measured.
constexpr uint64_t base_bytes = 48'000'000;
constexpr uint64_t simd_platform_bytes_per_pe = 3'300;
constexpr uint64_t mimd_platform_bytes_per_pe = 64'000; // an actor a PE, its stack touched
uint64_t frame_bytes_per_voxel(const VariantInfo& v, bool mimd) {
  if (mimd)
    return v.octree ? 80 : 120;
  if (v.octree)
    return 80;
  return v.precomposite ? 68 : 52;
}

} // namespace

uint64_t host_memory_estimate_bytes(const PlatformSpec& spec, const Dims& dims, const VariantInfo& v) {
  const bool mimd = spec.mimd();
  const auto pes = static_cast<uint64_t>(spec.integer("pe_count"));
  const uint64_t voxels = uint64_t{dims[0]} * dims[1] * dims[2];
  return base_bytes + pes * (mimd ? mimd_platform_bytes_per_pe : simd_platform_bytes_per_pe) +
         voxels * frame_bytes_per_voxel(v, mimd);
}

uint64_t available_host_memory_bytes() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  uint64_t kb = 0;
  std::string unit;
  while (in >> key >> kb >> unit)
    if (key == "MemAvailable:")
      return kb * 1024;
  return 0;
}

void admit_run(const PlatformSpec& spec, const Scene& scene, const std::vector<std::string>& variants,
               const AdmissionOptions& o) {
  if (!o.keep_going)
    for (const std::string& v : variants)
      admit_frame(spec, scene, v);
  if (o.ignore_host_memory)
    return;
  const std::optional<VolumeHeader> header = peek_volume(scene.volume_source, scene.raw);
  const uint64_t have = o.host_memory_bytes ? o.host_memory_bytes : available_host_memory_bytes();
  if (!header || have == 0)
    return;
  uint64_t need = 0;
  std::string worst;
  for (const std::string& name : variants) {
    const VariantInfo* v = nullptr;
    try {
      v = &find_variant(name);
    } catch (const InputError&) {
      continue; // its frame says so
    }
    const uint64_t n = host_memory_estimate_bytes(spec, header->dims, *v);
    if (n > need) {
      need = n;
      worst = v->name;
    }
  }
  if (need > have)
    throw InputError("the run needs about " + std::to_string(need) + " bytes of host memory (estimate for variant " +
                     worst + ", " + std::to_string(header->dims[0]) + "x" + std::to_string(header->dims[1]) + "x" +
                     std::to_string(header->dims[2]) + " voxels on " + spec.file() + ") but " +
                     (o.host_memory_bytes ? "--host-memory gives " : "the host has ") + std::to_string(have) +
                     " bytes" + (o.host_memory_bytes ? "" : " available (MemAvailable)") +
                     "; use a smaller volume or fewer PEs, or --ignore-host-memory to run it anyway");
}

void admit_frame(const PlatformSpec& spec, const Scene& scene, const std::string& variant) {
  const VariantInfo& v = find_variant(variant);
  const std::optional<VolumeHeader> header = peek_volume(scene.volume_source, scene.raw);
  if (!header)
    return;
  const Layout L = frame_layout(spec, header->dims);
  refuse_before_the_read(v, L, family_of(spec));
  admit_memory(spec, scene, v, L, header->byte_valued);
}

} // namespace pwsim
