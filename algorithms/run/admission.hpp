// Refusals before the work: what the platform, the scene and the volume's
// dims decide about a frame, said before the volume is read, classified or
// rendered (docs/architecture.md, "Refusals before the work"). The frame
// itself makes the same checks again; where the dims decide, its words and
// numbers are the ones said here.
#pragma once

#include <string>

#include "layout.hpp"
#include "platform_spec.hpp"
#include "scene.hpp"
#include "variants.hpp"

namespace pwsim {

// InputError for a registry row that cannot run on layout L: an octree
// variant on dims its blocks do not divide, or on blocks above 256 voxels
// a side (32-bit octree codes); a row without a MIMD program on a MIMD
// platform.
void refuse_what_cannot_run(const VariantInfo& v, const Layout& L, bool mimd);

// For a frame of `variant` with `scene` on `spec`, in render()'s order: an
// unknown variant; then, when the volume's header (or built-in name) gives
// its dims (peek_volume), the layout on the PE grid, refuse_what_cannot_run
// and the PE memory of the variant, filter and halo (check_memory's
// words). Exact for variant 0, precomposite, variant 1 and every MIMD
// frame when the volume's type fixes how its values are stored; otherwise
// the least the frame could need (values taken as bytes or float32,
// whichever is smaller; an octree without its nodes), refused with a note
// that it is a lower bound. Nothing when the header cannot say: the load
// says what is wrong.
void admit_frame(const PlatformSpec& spec, const Scene& scene, const std::string& variant);

} // namespace pwsim
