// Router traffic patterns for the micro-benchmarks: dst[pe] for every PE.
// Deterministic: random patterns take an explicit seed and use their own
// Fisher-Yates shuffle over SplitMix64, so the bytes do not depend on the
// standard library's distributions.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "topology.hpp"

namespace pwsim {

class SplitMix64 {
public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}
  uint64_t next();
  uint64_t below(uint64_t n); // uniform in [0, n), unbiased
private:
  uint64_t state_;
};

std::vector<uint32_t> random_permutation(uint32_t n, uint64_t seed);

// The named patterns of `pwsim netbench`. `seed` is used by "random" only.
// Returns nullopt for an unknown name or one the grid cannot have
// (transpose needs a square grid; bit-reversal a power-of-two PE count).
std::optional<std::vector<uint32_t>> router_pattern(const Topology& topo, std::string_view name,
                                                     uint64_t seed);
const std::vector<std::string>& router_pattern_names();

} // namespace pwsim
