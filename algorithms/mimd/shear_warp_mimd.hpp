// Parallel shear-warp on a MIMD machine (docs/shear-warp.md, "In
// parallel"): the distributed-memory formulation in slabs.
//
// The slices of the principal axis, in front-to-back order, are cut into P
// slabs of consecutive slices (PE p: slices floor(p S / P) up to
// floor((p + 1) S / P)); each PE holds its slab, as VolPack keeps a copy of
// the volume per principal axis. A frame:
//  1. rotation: each PE composites its slab into a partial intermediate
//     image (core/shear_warp.hpp, composite_slices), charged a bilinear
//     sample (the trilinear cost times 3/7: 3 multiplies for 7, the paper's
//     count) and an over-operator step per sample;
//  2. compositing: the partials are composited front over back along a
//     binary tree (at level s, PE p with p mod 2s = 0 receives PE p + s's
//     partial, one message of the slab's footprint in the intermediate
//     image: a 16-byte box and 8 bytes a pixel, C and A as float32), an
//     over-operator step a
//     pixel received; PE 0 then warps the whole intermediate image into
//     the screen image, a bilinear sample a pixel.
// Every message is a put of the MIMD machine (a SimGrid communication).
// The image is the sequential shear-warp's to double rounding (the tree
// associates the over operator differently).
#pragma once

#include "classify.hpp"
#include "frame.hpp"
#include "mimd_render.hpp"
#include "shear_warp.hpp"
#include "simulation.hpp"

namespace pwsim {

// The messages and bytes of the tree for P PEs and the footprints (closed
// form, for the report and the tests): P - 1 messages, the sum over the
// senders of 16 plus their merged footprint's pixels times 8.
struct ShearWarpTree {
  uint64_t messages = 0, bytes = 0;
};
ShearWarpTree shear_warp_tree(const ShearWarpFactors& f, const Dims& dims, uint32_t pes);

FrameResult render_shear_warp_mimd(Simulation& sim, const Classified& classified, const Vec3& view_deg,
                                   const FrameOptions& opt, MimdReport* report);

} // namespace pwsim
