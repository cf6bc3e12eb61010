// One render run: scene -> volume -> classification -> the variant's
// program on the simulated machine -> image, checked against the
// sequential ray caster, with the run report. The steps are the registry
// look-up (variants.hpp), the frame inputs, the program, the image check
// and the report (report.hpp).
#pragma once

#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <stop_token>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "family.hpp"
#include "host_team.hpp"
#include "run_result.hpp"
#include "scene.hpp"
#include "simulation.hpp"
#include "variant0.hpp"

namespace pwsim {

struct RenderRequest {
  Scene scene;
  std::string variant = "0";
  Fidelity fidelity = Fidelity::fast;
  IdealParts ideal; // parts of the machine made free (attribution.hpp)
  bool compare_with_raycaster = true;
  const Volume* volume = nullptr; // if set, used instead of loading the scene's volume
  // If set (with `volume`), the volume classified with the scene's
  // transfer functions and shading, used instead of classifying again: a
  // run of many frames classifies once.
  const Classified* classified = nullptr;
  // If set, the octrees of the run's frames, built once before them: a
  // frame of the volume and setting it holds takes them from it.
  const OctreeStore* octrees = nullptr;
  // If set, the VP plan made beforehand (variant0.hpp); a frame it was not
  // made for makes its own.
  const VpPlan* vp_plan = nullptr;
  // If set, frees `classified`: called once the frame reads it no more
  // (FrameOptions::classified_read) when nothing after the frame does (no
  // ray caster to compare with).
  std::function<void()> release_classified;
  // If set, frees the voxels of `volume`: called once the frame reads them
  // no more (FrameOptions::volume_read) when no ray caster runs after it.
  std::function<void()> release_volume;
  MimdOptions mimd;               // MIMD platforms: buffering and work stealing (its seed is in the report)
  std::vector<std::string> command_line; // the program's arguments, for the report (rerun.command_line)
  // Host threads a frame may use (FrameOptions::host_threads); the results
  // do not depend on it.
  unsigned host_threads = 1;
  // Called as the SIMD rotation goes (steps done, steps in all); empty: not at all.
  FrameProgress progress;
  // If set, called on HostInputsAhead's thread once the volume is read (and
  // the scene set from it), before it is classified and any octree built:
  // it may refuse the run (InputError, which get() throws), and returns
  // what the host-memory estimate knows of the run from then on
  // (HostInputs::host_case; admission.hpp, admit_volume).
  std::function<HostMemoryCase(const Volume&, const Scene&, HostTeam*)> admit_volume;
  // If set, the machine records every operation of the frame in it
  // (timeline.hpp); the caller writes it.
  Timeline* timeline = nullptr;
};

// The typed result and its JSON report.
struct RenderOutcome : RunResult {
  nlohmann::json report;
};

Volume load_scene_volume(const Scene& s);

// The frame's options: the scene's settings with the variant's fixed ones
// (VariantInfo::fixes) applied, and what the variant itself decides.
FrameOptions frame_options(const Scene& sc, const VariantInfo& v);

// The layout of a volume on a platform's PEs (InputError when it cannot have one).
Layout frame_layout(const PlatformSpec& spec, const Dims& dims);

// Before a run of frames on `spec` of `vol`: the octrees of the SIMD octree
// variants among `variants` at `threshold`, into `store`
// (RenderRequest::octrees). Nothing for a MIMD platform, or a layout the
// octree variants refuse; a variant name unknown here is left for its frame
// to refuse.
void add_octrees(OctreeStore& store, const PlatformSpec& spec, const Volume& vol, double threshold,
                 const std::vector<std::string>& variants);

// What frames need of the host and not of the simulation: the volume read
// and classified, for a run of frames the octrees of the SIMD octree
// variants among them (a lone frame builds its own, a PE at a time) and,
// for one frame of variant 0 or precomposite on a SIMD platform, its VP
// plan. A request that points at them (lend_to) gives the
// same report as one without, bit for bit; made while SimGrid loads the
// platform (HostInputsAhead), they cost the run nothing but the
// longer of the two. For the lone frame of a VP plan, `volume` keeps its
// dims, source and resampling but not its voxels: its program reads the
// classified volume only.
struct HostInputs {
  Scene scene; // the scene they were made with: the request's, with what SceneOfVolume set
  Volume volume;
  Classified classified;
  OctreeStore octrees; // knows `volume` by its address: a HostInputs stays where it was made
  std::optional<VpPlan> vp_plan;
  std::optional<HostMemoryCase> host_case; // RenderRequest::admit_volume's, when it was called
  void lend_to(RenderRequest& req) const;
  // lend_to, and `classified` and the voxels of `volume` may be freed once
  // the frame reads them no more (RenderRequest::release_classified,
  // release_volume): the lone frame's.
  void lend_to_lone_frame(RenderRequest& req);
};

// What a run's volume decides of its frames' scene, set in the request's
// scene once the volume is read and before it is classified (tables'
// threshold "auto", which the values decide). Called on HostInputsAhead's
// thread.
using SceneOfVolume = std::function<void(const Volume&, Scene&)>;

// The HostInputs of frames of `variants` with `req`'s scene on `spec`
// (with what `scene_of` sets in it),
// made on a thread of its own from construction (at get() instead with
// one host thread, req.host_threads, or when no thread can be had).
// `lone_frame`: `variants` is req.variant alone, run as one frame: its VP
// plan too, and get() throws what render() would throw first (an unknown
// variant, then the volume); otherwise what reading the volume throws.
// The thread colours the VP order alone (with req.host_threads - 1 threads
// in all) while the caller loads the platform; get()'s caller then joins
// the colouring (HostTeam) for what is left of it. Left without get()
// (the platform refused), it asks the thread to stop and waits only for
// the step it is in: a refusal is not kept waiting for a 256^3 frame's
// colouring.
// Whether a lone frame's colouring (its edges and lists, 16 bytes a
// voxel) outweighs the platform's host-memory estimate 8 times, from the
// volume's header: HostInputsAhead::plan_before_platform waits for it.
bool colouring_outweighs_platform(const PlatformSpec& spec, const RenderRequest& req, bool lone_frame,
                                  const SceneOfVolume& scene_of);

class HostInputsAhead {
public:
  HostInputsAhead(const PlatformSpec& spec, const RenderRequest& req, const std::vector<std::string>& variants,
                  bool lone_frame, SceneOfVolume scene_of = {});
  ~HostInputsAhead();
  HostInputsAhead(const HostInputsAhead&) = delete;
  HostInputsAhead& operator=(const HostInputsAhead&) = delete;
  std::unique_ptr<HostInputs> get();
  // Before the platform is loaded: returns once a lone frame's VP plan is
  // made, helping its colouring meanwhile, when the colouring's edges and
  // lists (16 bytes a voxel) outweigh the platform's estimate 8 times (the
  // run's peak is then the colouring alone: the platform comes after its
  // lists are gone); at once otherwise (the load goes beside the plan), or
  // without a thread of its own.
  void plan_before_platform();

private:
  std::stop_source stop_;
  std::shared_ptr<HostTeam> team_; // nullptr: no thread of its own
  std::future<std::unique_ptr<HostInputs>> made_;
  bool plan_first_ = false; // plan_before_platform waits
  bool planned_ = false;    // set (HostTeam::end) once the plan made ahead is made, or none will be
};

// Runs inside `sim` (calls Simulation::run or run_mimd). InputError on bad input.
RenderOutcome render(Simulation& sim, const RenderRequest& req);

} // namespace pwsim
