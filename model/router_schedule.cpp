#include "router_schedule.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>

namespace pwsim {

RouterSchedule schedule_router(const Topology& topo, std::span<const RouterRequest> requests) {
  const uint32_t channels = topo.channel_count();
  const auto n = static_cast<uint32_t>(requests.size());
  RouterSchedule s;
  s.pass_of.assign(n, 0);
  s.pass_begin.push_back(0);
  if (n == 0)
    return s;

  // Per-channel FIFO queues, laid out contiguously (counting sort by
  // channel, stable by cluster slot then submission order).
  std::vector<uint32_t> src_ch(n), dst_ch(n), slot(n);
  for (uint32_t m = 0; m < n; ++m) {
    const auto& r = requests[m];
    if (r.src_pe >= topo.pe_count() || r.dst_pe >= topo.pe_count())
      throw std::out_of_range("router request names a PE outside the machine");
    src_ch[m] = topo.cluster_of(r.src_pe);
    dst_ch[m] = topo.cluster_of(r.dst_pe);
    slot[m] = topo.slot_in_cluster(r.src_pe);
  }
  // Sorted by the key (channel, slot), stable, so equal keys keep their
  // submission order. The key is below channels x pes_per_cluster: one
  // counting pass, unless the messages are few against the keys (a
  // load-balancing transfer sends one), when a comparison sort is cheaper.
  const uint32_t per = topo.pes_per_cluster();
  const uint64_t keys = uint64_t{channels} * per;
  std::vector<uint32_t> order(n);
  if (uint64_t{n} * 16 < keys) {
    std::iota(order.begin(), order.end(), 0u);
    std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
      return uint64_t{src_ch[a]} * per + slot[a] < uint64_t{src_ch[b]} * per + slot[b];
    });
  } else {
    std::vector<uint32_t> at(keys + 1, 0);
    for (uint32_t m = 0; m < n; ++m)
      ++at[uint64_t{src_ch[m]} * per + slot[m] + 1];
    for (size_t k = 1; k < at.size(); ++k)
      at[k] += at[k - 1];
    for (uint32_t m = 0; m < n; ++m)
      order[at[uint64_t{src_ch[m]} * per + slot[m]]++] = m;
  }
  // Channels that still have pending messages, in index order, each with
  // its queue: order[head, end).
  struct Queue {
    uint32_t channel, head, end;
  };
  std::vector<Queue> busy;
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t c = src_ch[order[i]];
    if (busy.empty() || busy.back().channel != c)
      busy.push_back({c, i, i});
    ++busy.back().end;
  }

  // The pass that last took each destination channel: one entry per
  // channel, or, for a few messages, the destinations taken in this pass.
  const bool few = uint64_t{n} * 16 < channels;
  std::vector<uint32_t> taken(few ? 0 : channels, UINT32_MAX), taken_now;
  const auto take = [&](uint32_t d, uint32_t t) {
    if (!few) {
      const bool was = taken[d] == t;
      taken[d] = t;
      return !was;
    }
    if (std::find(taken_now.begin(), taken_now.end(), d) != taken_now.end())
      return false;
    taken_now.push_back(d);
    return true;
  };
  uint32_t remaining = n;
  s.circuits.reserve(n);
  for (uint32_t t = 0; remaining > 0; ++t) {
    // Rotating priority: start with the first busy channel at or after t mod C.
    const uint32_t start_ch = t % channels;
    const auto first = static_cast<size_t>(
        std::lower_bound(busy.begin(), busy.end(), start_ch, [](const Queue& q, uint32_t c) { return q.channel < c; }) -
        busy.begin());
    const size_t nb = busy.size();
    taken_now.clear();
    for (size_t i = 0; i < nb; ++i) {
      Queue& q = busy[(first + i) % nb];
      const uint32_t m = order[q.head];
      const uint32_t d = dst_ch[m];
      if (!take(d, t)) {
        ++s.collisions;
        continue;
      }
      s.pass_of[m] = t;
      s.circuits.push_back({m, q.channel, d});
      ++q.head;
      --remaining;
    }
    s.pass_begin.push_back(static_cast<uint32_t>(s.circuits.size()));
    std::erase_if(busy, [](const Queue& q) { return q.head == q.end; });
    s.passes = t + 1;
  }
  return s;
}

} // namespace pwsim
