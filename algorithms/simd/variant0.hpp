// Variant 0, the paper's base permutation warping, as an actor program on
// the machine model (docs/algorithms.md). Call from the controller actor
// (Simulation::run).
//
// Pre-processing (reported apart): classification (and shading) cost, the
// halo exchange (machine_kernels.hpp) and the PE memory check. Rotation:
// for every virtual processor (voxel q) in lock-step, its screen-space
// point s (geometry.hpp), the backward-mapped point p, the 8 (or 1)
// neighbours of p from the halo'd block or by router fetch beyond it, the
// sample, and a router send of (intensity, opacity, slot) to the PE that
// owns s. Compositing: local columns, then a binary tree over z-blocks
// (machine_kernels.hpp). The image is read from the tree's roots: made of
// the values that crossed the networks.
#pragma once

#include "classify.hpp"
#include "frame.hpp"
#include "layout.hpp"
#include "machine.hpp"

namespace pwsim {

FrameResult render_variant0(Machine& m, const Layout& layout, const Classified& c, const Vec3& view_deg,
                            const FrameOptions& opt);

} // namespace pwsim
