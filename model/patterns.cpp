#include "patterns.hpp"

#include <numeric>

namespace pwsim {

uint64_t SplitMix64::next() {
  uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

uint64_t SplitMix64::below(uint64_t n) {
  // Lemire-free rejection: reject the top partial range.
  const uint64_t limit = UINT64_MAX - UINT64_MAX % n;
  uint64_t x = next();
  while (x >= limit)
    x = next();
  return x % n;
}

std::vector<uint32_t> random_permutation(uint32_t n, uint64_t seed) {
  std::vector<uint32_t> p(n);
  std::iota(p.begin(), p.end(), 0u);
  SplitMix64 rng(seed);
  for (uint32_t i = n; i > 1; --i) {
    const auto j = static_cast<uint32_t>(rng.below(i));
    std::swap(p[i - 1], p[j]);
  }
  return p;
}

const std::vector<std::string>& router_pattern_names() {
  static const std::vector<std::string> names{"identity",    "conflict-free", "random", "transpose",
                                              "bit-reversal", "all-to-one",    "in-cluster"};
  return names;
}

std::optional<std::vector<uint32_t>> router_pattern(const Topology& topo, std::string_view name,
                                                     uint64_t seed) {
  const uint32_t n = topo.pe_count();
  std::vector<uint32_t> dst(n);
  if (name == "identity") {
    std::iota(dst.begin(), dst.end(), 0u);
  } else if (name == "conflict-free") {
    // Clusters permuted (cluster K -> K+1 mod C), slot j -> slot j: every
    // destination channel is wanted by exactly one source channel.
    const uint32_t c = topo.channel_count();
    for (uint32_t p = 0; p < n; ++p)
      dst[p] = topo.pe_of_slot((topo.cluster_of(p) + 1) % c, topo.slot_in_cluster(p));
  } else if (name == "random") {
    dst = random_permutation(n, seed);
  } else if (name == "transpose") {
    if (topo.rows != topo.cols)
      return std::nullopt;
    for (uint32_t p = 0; p < n; ++p)
      dst[p] = topo.pe(topo.col(p), topo.row(p));
  } else if (name == "bit-reversal") {
    if (n == 0 || (n & (n - 1)) != 0)
      return std::nullopt;
    uint32_t bits = 0;
    while ((1u << bits) < n)
      ++bits;
    for (uint32_t p = 0; p < n; ++p) {
      uint32_t r = 0;
      for (uint32_t b = 0; b < bits; ++b)
        r |= ((p >> b) & 1u) << (bits - 1 - b);
      dst[p] = r;
    }
  } else if (name == "all-to-one") {
    std::fill(dst.begin(), dst.end(), 0u);
  } else if (name == "in-cluster") {
    // Slot j -> slot j+1 of the same cluster: traffic never leaves a cluster.
    const uint32_t k = topo.pes_per_cluster();
    for (uint32_t p = 0; p < n; ++p)
      dst[p] = topo.pe_of_slot(topo.cluster_of(p), (topo.slot_in_cluster(p) + 1) % k);
  } else {
    return std::nullopt;
  }
  return dst;
}

} // namespace pwsim
