#include "step_schedule.hpp"

#include <algorithm>
#include <bit>

namespace pwsim {

namespace {

// Splits the edges `ids` of a d-regular bipartite multigraph (d even) into
// two d/2-regular halves by alternating along closed walks.
void euler_split(uint32_t vertices, uint32_t left, std::span<const std::pair<uint32_t, uint32_t>> edges,
                 const std::vector<uint32_t>& ids, std::vector<uint32_t>& a, std::vector<uint32_t>& b) {
  // Endpoints of the local edges, contiguous (the walk below is the hot loop).
  const auto n = static_cast<uint32_t>(ids.size());
  std::vector<uint32_t> lo(n), hi(n);
  for (uint32_t k = 0; k < n; ++k) {
    lo[k] = edges[ids[k]].first;
    hi[k] = left + edges[ids[k]].second;
  }
  std::vector<uint32_t> start(vertices + 1, 0);
  for (uint32_t k = 0; k < n; ++k) {
    ++start[lo[k] + 1];
    ++start[hi[k] + 1];
  }
  for (uint32_t v = 0; v < vertices; ++v)
    start[v + 1] += start[v];
  std::vector<uint32_t> pos(start.begin(), start.end() - 1);
  std::vector<uint32_t> adj(start[vertices]); // local edge indices
  for (uint32_t k = 0; k < n; ++k) {
    adj[pos[lo[k]]++] = k;
    adj[pos[hi[k]]++] = k;
  }
  std::copy(start.begin(), start.end() - 1, pos.begin());
  std::vector<uint8_t> used(n, 0);
  for (uint32_t v0 = 0; v0 < vertices; ++v0) {
    for (;;) {
      // A closed walk from v0 (every degree is even, so it returns there).
      uint32_t cur = v0;
      int colour = 0;
      bool moved = false;
      for (;;) {
        uint32_t p = pos[cur];
        const uint32_t end = start[cur + 1];
        while (p < end && used[adj[p]])
          ++p;
        pos[cur] = p;
        if (p == end)
          break;
        const uint32_t k = adj[p];
        pos[cur] = p + 1;
        used[k] = 1;
        (colour ? b : a).push_back(ids[k]);
        colour ^= 1;
        moved = true;
        cur = cur == lo[k] ? hi[k] : lo[k];
      }
      if (!moved)
        break;
    }
  }
}

void colour_rec(uint32_t vertices, uint32_t left, std::span<const std::pair<uint32_t, uint32_t>> edges,
                const std::vector<uint32_t>& ids, uint32_t degree, uint32_t base, std::vector<uint32_t>& colour) {
  if (degree == 1) {
    for (uint32_t id : ids)
      colour[id] = base;
    return;
  }
  std::vector<uint32_t> a, b;
  a.reserve(ids.size() / 2);
  b.reserve(ids.size() / 2);
  euler_split(vertices, left, edges, ids, a, b);
  colour_rec(vertices, left, edges, a, degree / 2, base, colour);
  colour_rec(vertices, left, edges, b, degree / 2, base + degree / 2, colour);
}

} // namespace

std::vector<uint32_t> edge_colour_regular_bipartite(uint32_t left, uint32_t right,
                                                    std::span<const std::pair<uint32_t, uint32_t>> edges,
                                                    uint32_t degree) {
  if (degree == 0 || !std::has_single_bit(degree))
    return {};
  std::vector<uint32_t> dl(left, 0), dr(right, 0);
  for (const auto& [l, r] : edges) {
    if (l >= left || r >= right)
      return {};
    ++dl[l];
    ++dr[r];
  }
  for (uint32_t d : dl)
    if (d != degree)
      return {};
  for (uint32_t d : dr)
    if (d != degree)
      return {};
  std::vector<uint32_t> ids(edges.size());
  for (uint32_t i = 0; i < ids.size(); ++i)
    ids[i] = i;
  std::vector<uint32_t> colour(edges.size(), 0);
  colour_rec(left + right, left, edges, ids, degree, 0, colour);
  return colour;
}

} // namespace pwsim
