// Variants 1-5 and `dynamic` (paper, Table 4.1; docs/paper.md, "The paper as read here"): linear
// octrees per PE sub-volume, empty-space removal, static or dynamic load
// balancing, as actor programs on the machine model.
//
// Node sampling: a node's centre c_n is transformed to screen space and
// rounded to the lattice, s_n = round(R (c_n - c) + c); the node takes one
// sample at s_n's backward-mapped point p_n = R^T (s_n - c) + c (within a
// voxel of the node, so the halo or the voxels carried with a moved node
// hold its neighbours), and sends that one value to the screen-space
// points P(q) of all its voxels q (the assignment of geometry.hpp). A node
// of k voxels costs one resample and k sends. In SIMD, node step i runs the
// i-th node of every PE; its sends take as many router operations as the
// largest of those nodes has voxels: only the maximum counts.
//
// Static balancing (done once per data set and classification, reported
// apart): repeat: find the PEs with the most and the fewest nodes (two ACU
// reductions); stop when the most is at most ceil(total / PEs), the
// optimum, or the two differ by at most 1; else move min(slack, half the
// difference) nodes if the difference exceeds the slack, or the most's
// excess over total / PEs, from the first to the second by router send,
// each node with the voxels around it that sampling needs (its
// (size + 2)^3 raw bytes).
//
// Dynamic balancing (per frame, in the frame time): before a node step,
// every PE with no node left reads its 8 X-net neighbours' counts (8
// shifts) and asks the one with the most for up to N nodes (fewer if it
// has fewer than N + 1: a donor keeps one). Donors serve requests in
// direction order N, NE, ... while they can; a request that finds its
// donor already drained is a collision. Nodes travel over the X-net.
//
// Both balancings decide on node counts alone (core/balance_plan.hpp, pure
// functions); this program carries the decisions out on the machine. So
// the PE memory the frame needs (memory.hpp: the octree after balancing,
// and with pre-compositing one pending sample per voxel of the PE's
// nodes) is known, and checked, before the rotation starts.
#pragma once

#include "frame.hpp"
#include "layout.hpp"
#include "machine.hpp"
#include "octree_nodes.hpp"

namespace pwsim {

FrameResult render_octree_variant(Machine& m, const FrameScene& scene, const OctreeVariant& variant,
                                  const BalanceOptions& bal, const OctreeStore* store, OctreeReport* report);

} // namespace pwsim
