// Refusals before the work: what the platform, the scene and the volume's
// dims decide about a frame, said before the volume is read, classified or
// rendered (docs/architecture.md, "Refusals before the work"). The frame
// itself makes the same checks again; where the dims decide, its words and
// numbers are the ones said here.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "family.hpp"
#include "host_team.hpp"
#include "layout.hpp"
#include "platform_spec.hpp"
#include "scene.hpp"
#include "variants.hpp"

namespace pwsim {

class MachineFamily; // family.hpp

// InputError for a registry row that cannot run on layout L, in the words
// of render.cpp's refuse_what_cannot_run: an octree variant on dims its
// blocks do not divide, a row the machine family does not run; and an
// octree variant on blocks above 256 voxels a side (32-bit octree codes,
// refused here only: the frame would throw std::invalid_argument, exit 1).
void refuse_before_the_read(const VariantInfo& v, const Layout& L, const MachineFamily& family);

// For a frame of `variant` with `scene` on `spec`, in render()'s order: an
// unknown variant; then, when the volume's header (or built-in name) gives
// its dims (peek_volume), the layout on the PE grid, refuse_before_the_read
// and the PE memory of the variant, filter and halo (check_memory's
// words). Exact for variant 0, precomposite, variant 1 and every MIMD
// frame when the volume's type fixes how its values are stored; otherwise
// the least the frame could need (values taken as bytes or float32,
// whichever is smaller; an octree without its nodes), refused with a note
// that it is a lower bound. Nothing when the header cannot say: the load
// says what is wrong.
void admit_frame(const PlatformSpec& spec, const Scene& scene, const std::string& variant);

// The host memory a run of one frame of `v` on `dims` on `spec` takes at
// its peak, estimated from measurements of whole runs on this kind of
// machine (admission.cpp: a base, the SimGrid platform's bytes a PE, a
// frame's bytes a voxel by kind of variant and, for a SIMD octree frame,
// bytes a node: how.octree_nodes once the volume is read, a node a voxel
// before; docs/architecture.md).
uint64_t host_memory_estimate_bytes(const PlatformSpec& spec, const Dims& dims, const VariantInfo& v,
                                    const HostMemoryCase& how = {});
// `how` with byte_volume from the scene's volume header (false when it
// cannot say).
HostMemoryCase host_case_of(const Scene& scene, HostMemoryCase how);
// MemAvailable of /proc/meminfo in bytes; 0 when it cannot be read.
uint64_t available_host_memory_bytes();

// Whether render setting `d` acts on a frame of row `v` on a platform of
// the MIMD family (`mimd`) or the SIMD one: its declaration's scope
// (SettingScope) holds the row's kind and the family, and the row does not
// fix the setting itself (VariantInfo::fixes).
bool setting_acts(const SettingDecl& d, const VariantInfo& v, bool mimd);
// The registry's rows `d` acts on, on `mimd`'s family: "1, 2, ..., precomposite-dynamic".
std::string rows_acted_on(const SettingDecl& d, bool mimd);
// An InputError for the first render setting of `scene` that is given a
// value other than its default while acting on no frame of the run (the
// rows `variants` on `spec`'s family), naming where it does act. A run of
// several frames takes a setting that acts on any one of them (tables
// with --node-sampling for every row; render --variants 0,5). Unknown
// names are skipped: their frames say so.
void refuse_settings_acting_nowhere(const PlatformSpec& spec, const Scene& scene,
                                    const std::vector<std::string>& variants);

struct AdmissionOptions {
  HostMemoryCase host_case;        // the run's case for the estimate (its byte_volume from the header)
  bool keep_going = false;         // a frame's own refusals are left to the frame (render --keep-going)
  uint64_t host_memory_bytes = 0;  // host memory a run may take; 0: available_host_memory_bytes()
  bool ignore_host_memory = false; // --ignore-host-memory: no host-memory refusal
  // The run's estimate is refined once the volume is read (admit_volume):
  // before the read, an octree frame's is taken without its nodes (the
  // least it can be), so that only a run that cannot fit whatever the
  // volume holds is refused there.
  bool refined_after_read = false;
};

// Before a run of frames of `variants`: admit_frame for each (unless
// keep_going), refuse_settings_acting_nowhere, then, when the volume's header gives its dims, an
// InputError when the largest frame's host_memory_estimate_bytes exceeds
// the host memory (unless ignore_host_memory). Returns the host memory the
// run was measured against (0 when it was not: no header, no MemAvailable,
// ignore_host_memory), for admit_volume.
uint64_t admit_run(const PlatformSpec& spec, const Scene& scene, const std::vector<std::string>& variants,
                   const AdmissionOptions& options);

// The octree nodes a SIMD frame of octree setting `ov` holds on `vol` laid
// out by L at `threshold` before any balancing: its PEs' octrees counted a
// PE at a time (pe_octree, none kept), on `team` (may be nullptr); with
// exact node sampling (`exact`: kept voxels split nodes, by the view) every
// voxel, the densest octree. The estimate's bound on the nodes.
uint64_t octree_nodes_bound(const Volume& vol, const Layout& L, const OctreeVariant& ov, double threshold, bool exact,
                            HostTeam* team);

// After the read, before the volume is classified and the octrees built:
// for a lone frame of `variant` with `scene` (as the volume left it) on
// `spec`, the host-memory case with the octree's nodes bounded
// (octree_nodes_bound; a SIMD octree frame only, else `options.host_case`
// with the volume's byte_volume), and an InputError when that estimate
// exceeds `have` bytes (admit_run's; nothing when 0 or ignore_host_memory).
HostMemoryCase admit_volume(const PlatformSpec& spec, const Scene& scene, const Volume& vol,
                            const std::string& variant, const AdmissionOptions& options, uint64_t have,
                            HostTeam* team = nullptr);

} // namespace pwsim
