// The MIMD static balance plan (mimd/mimd_render.hpp, step 2): who sends
// how much load to whom, and which of a donor's nodes make up each amount.
// Pure: every PE computes the same plan from the all-gathered loads. A
// load is a node count (the paper's criterion) or, balancing by work, the
// cycles the rotation will charge for the nodes; the rule is the same.
#pragma once

#include <cstdint>
#include <vector>

namespace pwsim {

// `amount` of load goes from PE `from` to PE `to`.
struct BalanceMove {
  uint32_t from = 0, to = 0;
  uint64_t amount = 0;
  bool operator==(const BalanceMove&) const = default;
};

// Every PE whose load is above the cap ceil(total / PEs) gives its excess to
// the PEs below the cap, matched in PE order: the donors in increasing PE
// order, each filling the lowest-numbered PE still below the cap up to it
// before moving on to the next. Afterwards no PE is above the cap. The
// moves come in that order; none when no PE is above the cap.
std::vector<BalanceMove> plan_balance(const std::vector<uint64_t>& load);

// How many nodes each of one donor's moves takes, in the moves' order: the
// donor sends its last nodes (`weights` are its nodes' loads, in list order;
// a move continues where the previous one stopped), taking the next node as
// long as the amount is not reached and taking it overshoots the amount by
// less than stopping would fall short. With unit weights: exactly the amount
// (while nodes last).
std::vector<uint32_t> nodes_per_move(const std::vector<uint64_t>& weights, const std::vector<uint64_t>& amounts);

// PE p's moves as a donor in `plan`: the receivers, and how many of its
// last nodes (loads `weights`, in list order) each takes (nodes_per_move).
struct DonorMoves {
  std::vector<uint32_t> to, nodes;
};
DonorMoves donor_moves(const std::vector<BalanceMove>& plan, uint32_t p, const std::vector<uint64_t>& weights);

} // namespace pwsim
