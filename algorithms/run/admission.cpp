#include "admission.hpp"

#include <algorithm>
#include <fstream>
#include <numeric>

#include "classify.hpp"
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

// The registry's row of `name`, or null for a name it does not know (the
// frame of that name refuses it itself, in its turn).
const VariantInfo* known_variant(const std::string& name) {
  try {
    return &find_variant(name);
  } catch (const InputError&) {
    return nullptr;
  }
}

// The frame's PE memory from the dims alone (its family's need beyond the
// block), refused in the frame's own words when it cannot fit.
void admit_memory(const PlatformSpec& spec, const Scene& scene, const VariantInfo& v, const Layout& L,
                  std::optional<bool> byte_valued) {
  const FrameOptions fo = frame_options(scene, v); // as the frame will have them
  const int64_t h = frame_halo(fo, L);
  const MachineFamily& family = family_of(spec);
  const FrameMemoryNeed extra = family.memory_need(v, fo, L, h);
  MemoryUse use = frame_memory(L, h, byte_valued.value_or(true), extra.extra_bytes);
  if (!byte_valued) { // the smaller of the two ways the values may be stored
    const MemoryUse as_float = frame_memory(L, h, false, extra.extra_bytes);
    if (as_float.total() < use.total())
      use = as_float;
  }
  const auto limit = static_cast<uint64_t>(spec.params().pe_memory_bytes);
  if (use.total() <= limit)
    return;
  const std::string& what = extra.what;
  const bool exact = extra.exact && byte_valued.has_value();
  const std::string note =
      exact ? "" : " (at least: " + std::string(!byte_valued ? "how the values are stored" : "the octree's nodes") +
                       " known only once the volume is read)";
  family.check_pe_memory(limit, spec.source_of("pe_memory_bytes"), use, what, note); // the file, or --machine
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
constexpr uint64_t base_bytes = 48'000'000; // the process before any platform or volume
} // namespace

uint64_t host_memory_estimate_bytes(const PlatformSpec& spec, const Dims& dims, const VariantInfo& v,
                                    const HostMemoryCase& how) {
  const auto pes = static_cast<uint64_t>(spec.params().pe_count);
  const uint64_t voxels = uint64_t{dims[0]} * dims[1] * dims[2];
  return base_bytes + family_of(spec).host_bytes(pes, voxels, v, how);
}

HostMemoryCase host_case_of(const Scene& scene, HostMemoryCase how) {
  const std::optional<VolumeHeader> header = peek_volume(scene.volume_source, scene.raw);
  how.byte_volume = header && header->byte_valued.value_or(false);
  return how;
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

bool setting_acts(const SettingDecl& d, const VariantInfo& v, bool mimd) {
  const uint8_t kind = !v.octree                                        ? every_voxel_rows
                       : v.octree->balancing == Balancing::static_slack ? static_octree_rows
                       : v.octree->balancing == Balancing::dynamic      ? dynamic_octree_rows
                                                                        : unbalanced_octree_rows;
  const bool fixed = std::any_of(v.fixes.begin(), v.fixes.end(), [&](const FixedSetting& f) { return f.key == d.key; });
  return (d.acts.rows & kind) && (mimd ? d.acts.mimd : d.acts.simd) && !fixed;
}

std::string rows_acted_on(const SettingDecl& d, bool mimd) {
  std::string out;
  for (const VariantInfo& v : variant_registry())
    if (setting_acts(d, v, mimd) && (mimd ? v.mimd != nullptr : v.simd != nullptr))
      out += (out.empty() ? "" : ", ") + v.name;
  return out;
}

void refuse_settings_acting_nowhere(const PlatformSpec& spec, const Scene& scene,
                                    const std::vector<std::string>& variants) {
  const RenderSettings defaults;
  const bool mimd = spec.mimd();
  for (const SettingDecl& d : render_settings()) {
    if (d.acts.everywhere() || d.get(scene.render) == d.get(defaults))
      continue;
    bool acts = false, named = false;
    std::string frames;
    for (const std::string& name : variants) {
      const VariantInfo* v = known_variant(name);
      if (!v)
        continue; // its frame says so
      named = true;
      acts = acts || setting_acts(d, *v, mimd);
      frames += (frames.empty() ? "" : ", ") + v->name;
    }
    if (acts || !named)
      continue;
    const std::string here = rows_acted_on(d, mimd);
    throw InputError("render." + std::string(d.key) + " = " + d.text(scene.render) + " acts on no frame of this run " +
                     "(variant" + (variants.size() > 1 ? "s " : " ") + frames + " on a " + (mimd ? "MIMD" : "SIMD") +
                     " platform): it acts on " + d.acts.words() +
                     (here.empty() ? std::string(" (none on this platform)") : " (here: " + here + ")") +
                     "; leave it at its default, " + d.text(defaults));
  }
  // The slack shapes the paper's one-at-a-time balancing only: the passes
  // balance in one round from the loads' prefix sums.
  if (scene.render.static_balancing == StaticBalancing::passes && scene.render.slack != defaults.slack)
    throw InputError("render.slack = " + find_setting("slack")->text(scene.render) +
                     " acts on no frame of this run: static_balancing = \"passes\" balances in one round from the "
                     "loads' prefix sums, without a slack; leave it at its default, " +
                     find_setting("slack")->text(defaults) + ", or choose static_balancing = \"serial\"");
}

namespace {

// The refusal of a run whose estimate `need` (of frame `worst`, on `dims`)
// exceeds `have`: "about" it, or "at least" (`least`: before the octree's
// nodes are known); `note` says what the estimate knew of the nodes.
[[noreturn]] void refuse_host_memory(const PlatformSpec& spec, const AdmissionOptions& o, uint64_t need,
                                     uint64_t have, const std::string& worst, const Dims& dims, bool least,
                                     const std::string& note) {
  throw InputError("the run needs " + std::string(least ? "at least " : "about ") + std::to_string(need) +
                   " bytes of host memory (estimate for variant " + worst + ", " + std::to_string(dims[0]) + "x" +
                   std::to_string(dims[1]) + "x" + std::to_string(dims[2]) + " voxels on " + spec.file() + note +
                   ") but " + (o.host_memory_bytes ? "--host-memory gives " : "the host has ") +
                   std::to_string(have) + " bytes" + (o.host_memory_bytes ? "" : " available (MemAvailable)") +
                   "; use a smaller volume or fewer PEs, or --ignore-host-memory to run it anyway");
}

// Whether the estimate of a frame of `v` on `spec` takes its octree's
// nodes from the volume (admit_volume): a SIMD octree frame.
bool nodes_from_volume(const PlatformSpec& spec, const VariantInfo& v) {
  return v.octree && family_of(spec).takes_host_plans();
}

} // namespace

uint64_t admit_run(const PlatformSpec& spec, const Scene& scene, const std::vector<std::string>& variants,
                   const AdmissionOptions& o) {
  if (!o.keep_going)
    for (const std::string& v : variants)
      admit_frame(spec, scene, v);
  refuse_settings_acting_nowhere(spec, scene, variants);
  if (o.ignore_host_memory)
    return 0;
  const std::optional<VolumeHeader> header = peek_volume(scene.volume_source, scene.raw);
  const uint64_t have = o.host_memory_bytes ? o.host_memory_bytes : available_host_memory_bytes();
  if (!header || have == 0)
    return 0;
  uint64_t need = 0;
  std::string worst;
  bool least = false; // the worst frame's estimate is taken without its octree's nodes
  for (const std::string& name : variants) {
    const VariantInfo* v = known_variant(name);
    if (!v)
      continue; // its frame says so
    HostMemoryCase how = o.host_case;
    how.byte_volume = header->byte_valued.value_or(false);
    const bool later = o.refined_after_read && how.lone_without_reference && nodes_from_volume(spec, *v);
    if (later) { // the least it can be: no node, a coded classification; the volume says once read
      how.octree_nodes = 0;
      how.byte_volume = true;
    }
    const uint64_t n = host_memory_estimate_bytes(spec, header->dims, *v, how);
    if (n > need) {
      need = n;
      worst = v->name;
      least = later;
    }
  }
  if (need > have)
    refuse_host_memory(spec, o, need, have, worst, header->dims, least,
                       least ? ", without its octree's nodes, counted once the volume is read" : "");
  return have;
}

uint64_t octree_nodes_bound(const Volume& vol, const Layout& L, const OctreeVariant& ov, double threshold, bool exact,
                            HostTeam* team) {
  if (exact)
    return uint64_t{L.vol[0]} * L.vol[1] * L.vol[2];
  const uint32_t P = L.grid.pe_count();
  std::vector<uint64_t> nodes(P, 0);
  const size_t least = std::max<size_t>(1, kHostPartLeast / std::max<uint32_t>(L.voxels_per_pe(), 1));
  for_parts(team, P, least, [&](size_t lo, size_t hi) {
    for (size_t p = lo; p < hi; ++p)
      nodes[p] = pe_octree(vol, L, static_cast<uint32_t>(p), ov, threshold).size();
  });
  return std::accumulate(nodes.begin(), nodes.end(), uint64_t{0});
}

HostMemoryCase admit_volume(const PlatformSpec& spec, const Scene& scene, const Volume& vol,
                            const std::string& variant, const AdmissionOptions& o, uint64_t have, HostTeam* team) {
  HostMemoryCase how = host_case_of(scene, o.host_case);
  const VariantInfo* v = known_variant(variant);
  if (!v || !nodes_from_volume(spec, *v) || !how.lone_without_reference)
    return how; // the estimate takes no nodes (host_bytes)
  Layout L;
  try {
    L = frame_layout(spec, vol.dims);
    refuse_before_the_read(*v, L, family_of(spec));
  } catch (const InputError&) {
    return how; // the frame refuses it, in its words
  }
  const FrameOptions fo = frame_options(scene, *v);
  // Its classification is coded (1 byte a voxel in the blocks) when the
  // values are bytes and nothing shades them (classify.hpp).
  how.byte_volume = !scene.shading && volume_byte_valued(vol, team);
  how.octree_nodes = octree_nodes_bound(vol, L, *v->octree, scene.threshold, fo.exact_node_sampling, team);
  const uint64_t need = host_memory_estimate_bytes(spec, vol.dims, *v, how);
  if (have != 0 && !o.ignore_host_memory && need > have)
    refuse_host_memory(spec, o, need, have, v->name, vol.dims, false,
                       ", its octree's " + std::to_string(*how.octree_nodes) + " nodes counted from the volume");
  return how;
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
