#include "balance_plan.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "mimd_balance_plan.hpp"

namespace pwsim {

namespace {

// The first (lowest-numbered) largest and smallest entries of a list,
// kept by two tournament trees as single entries change: each plan step
// costs O(log P) instead of a scan of every PE.
class Extremes {
public:
  explicit Extremes(const std::vector<uint32_t>& v) : v_(v), leaves_(std::bit_ceil(std::max<size_t>(v.size(), 1))) {
    big_.assign(2 * leaves_, 0);
    small_.assign(2 * leaves_, 0);
    for (size_t i = 0; i < leaves_; ++i)
      big_[leaves_ + i] = small_[leaves_ + i] = i;
    for (size_t n = leaves_ - 1; n >= 1; --n)
      pull(n);
  }
  size_t first_largest() const { return big_[1]; }
  size_t first_smallest() const { return small_[1]; }
  // Entry i of the list has a new value.
  void changed(size_t i) {
    for (size_t n = (leaves_ + i) / 2; n >= 1; n /= 2)
      pull(n);
  }

private:
  // Past the list's end: never the largest nor the smallest. Ties go to
  // the left child, the lower-numbered entries.
  uint64_t big_value(size_t i) const { return i < v_.size() ? v_[i] : 0; }
  uint64_t small_value(size_t i) const { return i < v_.size() ? v_[i] : uint64_t{UINT32_MAX} + 1; }
  void pull(size_t n) {
    const size_t l = 2 * n, r = l + 1;
    big_[n] = big_value(big_[l]) >= big_value(big_[r]) ? big_[l] : big_[r];
    small_[n] = small_value(small_[l]) <= small_value(small_[r]) ? small_[l] : small_[r];
  }
  const std::vector<uint32_t>& v_;
  size_t leaves_;
  std::vector<size_t> big_, small_;
};

} // namespace

StaticPlan plan_static_balance(std::vector<uint32_t> held, uint32_t slack) {
  StaticPlan plan;
  const size_t P = held.size();
  if (P == 0)
    return plan;
  const uint64_t total = std::accumulate(held.begin(), held.end(), uint64_t{0});
  const double target = static_cast<double>(total) / P;
  const auto cap = static_cast<size_t>(std::ceil(target));
  Extremes ext(held);
  for (;;) {
    const size_t pmax = ext.first_largest(), pmin = ext.first_smallest();
    const size_t most = held[pmax], fewest = held[pmin];
    ++plan.iterations;
    if (most <= cap || most - fewest <= 1)
      break; // the maximum cannot drop further
    const size_t diff = most - fewest;
    size_t amount = diff > slack ? slack : static_cast<size_t>(std::floor(most - target));
    amount = std::clamp<size_t>(amount, 1, diff / 2);
    plan.moves.push_back({static_cast<uint32_t>(pmax), static_cast<uint32_t>(pmin), static_cast<uint32_t>(amount)});
    held[pmax] -= static_cast<uint32_t>(amount);
    held[pmin] += static_cast<uint32_t>(amount);
    ext.changed(pmax);
    ext.changed(pmin);
  }
  return plan;
}

std::vector<std::vector<uint32_t>> router_passes(std::span<const NodeMove> moves) {
  std::vector<std::vector<uint32_t>> passes;
  // Per PE, the passes its moves took so far as a sender and as a
  // receiver, each list sorted.
  std::unordered_map<uint32_t, std::vector<uint32_t>> sent, received;
  const auto taken = [](const std::vector<uint32_t>& v, uint32_t k) { return std::binary_search(v.begin(), v.end(), k); };
  for (uint32_t i = 0; i < moves.size(); ++i) {
    std::vector<uint32_t>& s = sent[moves[i].from];
    std::vector<uint32_t>& r = received[moves[i].to];
    uint32_t k = 0;
    while (taken(s, k) || taken(r, k))
      ++k;
    if (k == passes.size())
      passes.emplace_back();
    passes[k].push_back(i);
    s.insert(std::upper_bound(s.begin(), s.end(), k), k);
    r.insert(std::upper_bound(r.begin(), r.end(), k), k);
  }
  return passes;
}

PassPlan plan_static_passes(const std::vector<uint32_t>& nodes_per_pe) {
  PassPlan plan;
  for (const BalanceMove& m : plan_balance(std::vector<uint64_t>(nodes_per_pe.begin(), nodes_per_pe.end())))
    plan.moves.push_back({m.from, m.to, static_cast<uint32_t>(m.amount)});
  plan.passes = router_passes(plan.moves);
  return plan;
}

uint32_t torus_neighbour(const PeGrid& g, uint32_t pe, int dir) {
  static constexpr std::array<int, x_net_dirs> drow{-1, -1, 0, 1, 1, 1, 0, -1};
  static constexpr std::array<int, x_net_dirs> dcol{0, 1, 1, 1, 0, -1, -1, -1};
  const auto wrap = [](int64_t v, uint32_t n) {
    const auto m = static_cast<int64_t>(n);
    return static_cast<uint32_t>(((v % m) + m) % m);
  };
  return g.pe(wrap(int64_t{g.row(pe)} + drow[static_cast<size_t>(dir)], g.rows),
              wrap(int64_t{g.col(pe)} + dcol[static_cast<size_t>(dir)], g.cols));
}

DirRequests plan_dynamic_requests(std::span<const uint32_t> left, const NeighbourFn& nb, uint32_t n) {
  DirRequests asks;
  for (uint32_t p = 0; p < left.size(); ++p) {
    if (left[p] != 0)
      continue;
    int best = -1;
    uint32_t most = 1;
    for (int d = 0; d < x_net_dirs; ++d) {
      const uint32_t q = nb(p, d);
      if (left[q] > most) {
        most = left[q];
        best = d;
      }
    }
    if (best >= 0)
      asks[static_cast<size_t>(best)].push_back({p, std::min(n, most - 1)});
  }
  return asks;
}

ServeResult serve_requests(std::span<const NodeRequest> asks, int dir, std::vector<uint32_t>& left,
                           const NeighbourFn& nb) {
  ServeResult s;
  if (asks.empty())
    return s;
  std::vector<uint8_t> sending(left.size(), 0);
  for (const auto& [req, want] : asks) {
    const uint32_t donor = nb(req, dir);
    const uint32_t can = left[donor];
    const uint32_t give = std::min(want, can > 1 ? can - 1 : 0u);
    if (give < want)
      ++s.collisions; // drained by an earlier requester this step
    if (give == 0 || sending[donor])
      continue;
    sending[donor] = 1;
    left[donor] -= give;
    s.gives.push_back({donor, req, give});
  }
  for (const auto& g : s.gives) // the transfer is done: the requesters hold them
    left[g.requester] += g.count;
  return s;
}

DynamicStep plan_dynamic_step(std::vector<uint32_t>& left, const NeighbourFn& nb, uint32_t n) {
  DynamicStep step;
  step.idle = std::find(left.begin(), left.end(), 0u) != left.end();
  if (!step.idle)
    return step;
  const DirRequests asks = plan_dynamic_requests(left, nb, n);
  for (int d = 0; d < x_net_dirs; ++d)
    step.served[static_cast<size_t>(d)] = serve_requests(asks[static_cast<size_t>(d)], d, left, nb);
  return step;
}

DynamicOutcome play_dynamic_balance(std::span<const uint32_t> counts, const NeighbourFn& nb, uint32_t n) {
  const size_t P = counts.size();
  DynamicOutcome out;
  out.nodes.resize(P);
  uint32_t id = 0;
  for (size_t p = 0; p < P; ++p)
    for (uint32_t k = 0; k < counts[p]; ++k)
      out.nodes[p].push_back(id++);
  out.moved.assign(id, 0);
  std::vector<size_t> next(P, 0);
  std::vector<uint32_t> left(P);
  for (;;) {
    bool any = false;
    for (size_t p = 0; p < P; ++p) {
      left[p] = static_cast<uint32_t>(out.nodes[p].size() - next[p]);
      any |= left[p] != 0;
    }
    if (!any)
      return out;
    const DynamicStep step = plan_dynamic_step(left, nb, n);
    for (const ServeResult& s : step.served) {
      std::vector<std::vector<uint32_t>> packed(s.gives.size());
      for (size_t g = 0; g < s.gives.size(); ++g)
        for (uint32_t k = 0; k < s.gives[g].count; ++k) {
          auto& from = out.nodes[s.gives[g].donor];
          packed[g].push_back(from.back());
          out.moved[from.back()] = 1;
          from.pop_back();
        }
      for (size_t g = 0; g < s.gives.size(); ++g)
        for (uint32_t node : packed[g])
          out.nodes[s.gives[g].requester].push_back(node);
    }
    for (size_t p = 0; p < P; ++p)
      if (next[p] < out.nodes[p].size())
        ++next[p];
  }
}

} // namespace pwsim
