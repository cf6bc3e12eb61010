// The load-balancing decisions of the octree variants as pure functions of
// node counts (the rules are stated in simd/octree_variants.hpp). The SIMD
// program carries each decision out on the machine (reductions, router
// sends, X-net shifts); these functions only decide. No machine model.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "layout.hpp"

namespace pwsim {

// ---- Static balancing (once per data set and classification).

// `count` nodes from the end of PE `from`'s list to PE `to`.
struct NodeMove {
  uint32_t from = 0, to = 0, count = 0;
  bool operator==(const NodeMove&) const = default;
};
struct StaticPlan {
  std::vector<NodeMove> moves; // in the order they are made
  // Rounds of the two reductions (most, fewest): one per move and the
  // round that finds nothing more to do.
  uint64_t iterations = 0;
};
// Repeat: find the PE with the most nodes and the one with the fewest (the
// first of equals); stop when the most is at most ceil(total / PEs) or the
// two differ by at most 1; else move min(slack, half the difference) nodes
// when the difference exceeds `slack`, otherwise the most's excess over
// total / PEs (rounded down), at least 1 and at most half the difference.
StaticPlan plan_static_balance(std::vector<uint32_t> nodes_per_pe, uint32_t slack);

// ---- Static balancing in router passes ([render] static_balancing = "passes").

// Moves grouped into router passes: every pass's moves have distinct
// senders and distinct receivers (one plural router send each).
struct PassPlan {
  std::vector<NodeMove> moves;               // in the plan's order
  std::vector<std::vector<uint32_t>> passes; // indices into `moves`, pass after pass, each rising
};
// The passes of `moves`: each move, in order, in the first pass in which
// neither its sender nor its receiver has a move yet (a greedy colouring
// of the moves' graph: at most the most moves of one PE as a sender plus
// the most of one PE as a receiver, less one).
std::vector<std::vector<uint32_t>> router_passes(std::span<const NodeMove> moves);
// The whole static balancing of `nodes_per_pe` in one round: from the
// prefix sums of the loads' excesses over the cap ceil(total / PEs) and of
// the deficits under it, every PE above the cap gives its excess to the
// PEs below it whose deficits cover that range of the prefix (the MIMD
// plan's matching, mimd_balance_plan.hpp: donors and receivers in PE
// order), in router passes (router_passes). Afterwards no PE is above the
// cap: the largest count is the paper's (plan_static_balance's).
PassPlan plan_static_passes(const std::vector<uint32_t>& nodes_per_pe);

// ---- Dynamic balancing (before each node step of a frame).

// The 8 X-net directions by index 0..7: N, NE, E, SE, S, SW, W, NW (the
// order of the machine model's all_dirs). Direction (d + 4) % 8 is d's
// opposite.
inline constexpr int x_net_dirs = 8;
// The PE one hop from `pe` in direction `dir` (the caller's X-net).
using NeighbourFn = std::function<uint32_t(uint32_t pe, int dir)>;
// The 8-neighbour torus of a PE grid (row 0 the top row, N towards it, E
// towards higher columns, both axes wrapping), as the machine's topology.
uint32_t torus_neighbour(const PeGrid& g, uint32_t pe, int dir);

// An idle PE's request to one neighbour: up to `want` nodes.
struct NodeRequest {
  uint32_t requester = 0, want = 0;
  bool operator==(const NodeRequest&) const = default;
};
// Requests by the direction of the donor as seen from the requester, each
// list in PE order.
using DirRequests = std::array<std::vector<NodeRequest>, x_net_dirs>;
// Every PE with no node left (left[p] == 0) asks the neighbour with the
// most nodes left (the first direction of equals) for min(n, most - 1)
// nodes; a PE whose neighbours all have at most one node asks nobody.
DirRequests plan_dynamic_requests(std::span<const uint32_t> left, const NeighbourFn& nb, uint32_t n);

// `count` nodes from `donor` to `requester`.
struct NodeGive {
  uint32_t donor = 0, requester = 0, count = 0;
  bool operator==(const NodeGive&) const = default;
};
struct ServeResult {
  std::vector<NodeGive> gives; // in request order; each donor once
  uint64_t collisions = 0;     // requests given fewer than they wanted
};
// The donors of direction `dir` serve its requests in order: give =
// min(want, can - 1) where can = left[donor] now (a donor keeps the node
// it runs this step); a request given less than it wanted is a collision;
// a donor sends at most once per direction. `left` is updated as the
// nodes move: donors' counts drop as they give, requesters' rise once the
// direction's transfer is done (so a later direction sees them).
ServeResult serve_requests(std::span<const NodeRequest> asks, int dir, std::vector<uint32_t>& left,
                           const NeighbourFn& nb);

// One dynamic-balancing step: whether some PE was idle (then the counts
// are exchanged and requests made), and what each direction served.
struct DynamicStep {
  bool idle = false;
  std::array<ServeResult, x_net_dirs> served;
};
// `left` = nodes left per PE before the step; updated as serve_requests.
DynamicStep plan_dynamic_step(std::vector<uint32_t>& left, const NeighbourFn& nb, uint32_t n);

// A whole frame's dynamic balancing played on node identities alone: PE p
// starts with nodes first[p] .. first[p] + counts[p] - 1 (ids numbered PE
// by PE), runs one node a step, and balances before every step; a donor
// gives the nodes from the end of its list, last first, and the requester
// appends them. Returns each PE's list once all steps are done (the nodes
// it ran, in order) and which nodes crossed the X-net at least once.
struct DynamicOutcome {
  std::vector<std::vector<uint32_t>> nodes; // per PE: node ids
  std::vector<uint8_t> moved;               // per node id
};
DynamicOutcome play_dynamic_balance(std::span<const uint32_t> counts, const NeighbourFn& nb, uint32_t n);

} // namespace pwsim
