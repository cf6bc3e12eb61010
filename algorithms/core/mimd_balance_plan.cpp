#include "mimd_balance_plan.hpp"

#include <algorithm>
#include <numeric>

namespace pwsim {

std::vector<BalanceMove> plan_balance(const std::vector<uint64_t>& load) {
  const auto pes = static_cast<uint32_t>(load.size());
  std::vector<BalanceMove> plan;
  if (pes == 0)
    return plan;
  const uint64_t total = std::accumulate(load.begin(), load.end(), uint64_t{0});
  const uint64_t cap = (total + pes - 1) / pes;
  std::vector<uint64_t> have(load);
  uint32_t receiver = 0;
  for (uint32_t donor = 0; donor < pes; ++donor)
    while (have[donor] > cap) {
      while (receiver < pes && have[receiver] >= cap)
        ++receiver;
      if (receiver >= pes)
        break;
      const uint64_t k = std::min(have[donor] - cap, cap - have[receiver]);
      plan.push_back({donor, receiver, k});
      have[donor] -= k;
      have[receiver] += k;
    }
  return plan;
}

std::vector<uint32_t> nodes_per_move(const std::vector<uint64_t>& weights, const std::vector<uint64_t>& amounts) {
  std::vector<uint32_t> taken;
  taken.reserve(amounts.size());
  size_t end = weights.size(); // the donor's nodes not yet sent: [0, end)
  for (const uint64_t amount : amounts) {
    uint64_t sent = 0;
    uint32_t nodes = 0;
    while (end > 0 && sent < amount) {
      const uint64_t w = weights[end - 1];
      if (sent + w > amount && sent + w - amount >= amount - sent)
        break;
      sent += w;
      ++nodes;
      --end;
    }
    taken.push_back(nodes);
  }
  return taken;
}

DonorMoves donor_moves(const std::vector<BalanceMove>& plan, uint32_t p, const std::vector<uint64_t>& weights) {
  DonorMoves d;
  std::vector<uint64_t> amounts;
  for (const BalanceMove& mv : plan)
    if (mv.from == p) {
      d.to.push_back(mv.to);
      amounts.push_back(mv.amount);
    }
  d.nodes = nodes_per_move(weights, amounts);
  return d;
}

} // namespace pwsim
