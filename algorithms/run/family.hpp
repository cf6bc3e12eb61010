// The machine family as a type: what differs between the SIMD (MasPar) and
// the MIMD machine models in a run. Each family runs a frame's program on
// its machine, totals the machine's counters by the unit that carried them
// (not by label), gives the figures whose meaning differs (nodes, load
// balancing) and writes its own report parts and summary line. The
// families are family_simd.cpp and family_mimd.cpp; family_of() is the one
// place that picks one, from the platform. Adding a family: a class here,
// its machine in model/, and that choice.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "memory.hpp"
#include "run_result.hpp"
#include "timeline.hpp"

namespace pwsim {

class PlatformSpec;
class Simulation;
class Timeline;
struct FrameInputs;

// A frame's PE memory as the family's programs check it, from the dims
// alone (admission.hpp): what a PE needs besides its block, table, samples
// and columns (`exact` false when the voxels add to it), and the words the
// frame's own check names it by.
// What the host-memory estimate knows of a run beside the platform, the
// dims and the variant.
struct HostMemoryCase {
  bool lone_without_reference = false; // one frame, no ray caster: it frees what it has read (render.cpp)
  bool lean_platform = false;          // the fast fidelity's platform: no private link a PE (lean_xnet.hpp)
  bool byte_volume = false;            // the volume's values are bytes (its header says so)
  // A SIMD octree frame's nodes as the volume read bounds them
  // (admit_volume); unset before the read: a node a voxel, the densest.
  std::optional<uint64_t> octree_nodes;
};

struct FrameMemoryNeed {
  uint64_t extra_bytes = 0;
  bool exact = true;
  std::string what;
};

// Load balancing as the report's load_balancing section gives it.
struct BalancingFigures {
  uint64_t transfers = 0, nodes_moved = 0, bytes = 0;
  double time_s = 0;    // load_balancing.time_s
  double apart_s = 0;   // time_s.load_balancing: balancing timed apart from the frame
};

class MachineFamily {
public:
  virtual ~MachineFamily() = default;
  // "simd" or "mimd" (the report's platform.model).
  virtual const char* name() const = 0;
  // The family's part of the platform's facts (clusters, nodes).
  virtual void describe(Simulation& sim, PlatformFacts& p) const = 0;
  // Runs the variant's program for the frame on the family's machine:
  // fills r.frame, r.per_op, r.traffic and the family's own result.
  virtual void run(Simulation& sim, const FrameInputs& in, Fidelity fidelity, Timeline* timeline,
                   RunResult& r) const = 0;
  // The volume's blocks on the family's PEs (InputError when it cannot have any).
  virtual Layout layout(const PlatformSpec& spec, const Dims& dims) const = 0;
  // Whether the host builds a run's octrees and variant 0's VP order ahead
  // of the frames (HostInputs): the SIMD programs take them; the MIMD
  // programs build their own, a PE actor at a time.
  virtual bool takes_host_plans() const = 0;
  // Whether the variant has a program for this family; the reason when not.
  virtual bool runs(const VariantInfo& v) const = 0;
  virtual std::string why_not(const VariantInfo& v) const = 0;
  // A --timeline's options for a machine of `pes` PEs: which PEs get tracks.
  virtual void timeline_options(TimelineOptions& to, uint32_t pes) const = 0;
  // Admission before the volume is read (admission.cpp): the frame's PE
  // memory beyond its block, the refusal in the family's frame's own
  // words, and the host bytes a run of `voxels` on `pes` PEs needs.
  virtual FrameMemoryNeed memory_need(const VariantInfo& v, const FrameOptions& fo, const Layout& L,
                                      int64_t halo) const = 0;
  virtual void check_pe_memory(uint64_t limit, const std::string& file, const MemoryUse& use,
                               const std::string& what, const std::string& note) const = 0;
  virtual uint64_t host_bytes(uint64_t pes, uint64_t voxels, const VariantInfo& v, const HostMemoryCase& how) const = 0;
  // What the report's "fidelity" says.
  virtual std::string fidelity(const RunResult& r) const = 0;

  // Nodes (voxels for variant 0), the largest per PE after and before
  // balancing, and the per-PE counts (empty where there are none).
  virtual uint64_t nodes_total(const RunResult& r) const = 0;
  virtual uint32_t max_nodes_per_pe(const RunResult& r) const = 0;
  virtual uint32_t max_nodes_per_pe_before(const RunResult& r) const = 0;
  virtual const std::vector<uint32_t>& nodes_per_pe_before(const RunResult& r) const = 0;
  virtual const std::vector<uint32_t>& nodes_per_pe_after(const RunResult& r) const = 0;
  virtual BalancingFigures balancing(const RunResult& r) const = 0;

  // The report's parts that are the family's own: its nodes and exact
  // sampling figures, its traffic ("router", "xnet", "network",
  // "operations"), its balancing figures, pre-compositing, and a section
  // of its own (MIMD: "mimd").
  virtual void report_nodes(nlohmann::json& j, const RunResult& r) const = 0;
  virtual void report_traffic(nlohmann::json& j, const RunResult& r) const = 0;
  virtual void report_balancing(nlohmann::json& j, const RunResult& r) const = 0;
  virtual void report_precompositing(nlohmann::json& j, const RunResult& r) const = 0;
  virtual void report_own(nlohmann::json& j, const RunResult& r) const = 0;

  // The console summary's machine line (pwsim render) and what the first
  // line says of the run ("fidelity fast", "MIMD, seed 1").
  virtual std::string summary_traffic(const RunResult& r) const = 0;
  virtual std::string summary_run(const RunResult& r) const = 0;
};

const MachineFamily& simd_family();
const MachineFamily& mimd_family();
// The family of a platform: the one choice between them.
const MachineFamily& family_of(const PlatformSpec& spec);

// Shared by both families' reports.
nlohmann::json operations_json(const RunResult& r);
// A pre-composited frame's "precompositing" section: its segments and the
// samples they composite (both families; MIMD adds its network's figures).
nlohmann::json precompositing_json(const RunResult& r);
void exact_sampling_json(nlohmann::json& j, const OctreeReport& o);

} // namespace pwsim
