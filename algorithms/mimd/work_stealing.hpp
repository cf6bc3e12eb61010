// The work-stealing rules of the MIMD frames (variant dynamic), apart from
// the machine that times them: how many items one steal takes, and which
// victim a thief probes next. mimd_render.cpp charges each probe and
// steal as router round trips; these say only what is taken from whom.
#pragma once

#include <algorithm>
#include <cstdint>

#include "patterns.hpp"

namespace pwsim {

// Items a thief takes from a victim with `avail` items not yet taken: half
// of them rounded down, at most `chunk`; none when fewer than 2 (the victim
// keeps its last item).
constexpr uint32_t steal_size(uint32_t avail, uint32_t chunk) {
  return avail < 2 ? 0 : std::min(chunk, avail / 2);
}

// A thief's victims: after a successful steal the same victim again;
// otherwise a PE other than itself, uniform, from SplitMix64 of the seed
// and the thief (drawn only when there is no victim to return to, so a
// seed gives the same sequence of probes whatever the steals' sizes).
class VictimChoice {
public:
  VictimChoice(uint64_t seed, uint32_t thief, uint32_t pes)
      : rng_(seed * 0x9E3779B97F4A7C15ull + thief), thief_(thief), pes_(pes) {}

  uint32_t next() {
    if (last_ >= 0)
      return static_cast<uint32_t>(last_);
    auto v = static_cast<uint32_t>(rng_.below(pes_ - 1));
    return v >= thief_ ? v + 1 : v; // anyone but itself
  }
  void succeeded(uint32_t victim) { last_ = victim; }
  void failed() { last_ = -1; }

private:
  SplitMix64 rng_;
  uint32_t thief_, pes_;
  int64_t last_ = -1; // the victim of the last successful steal, or none
};

} // namespace pwsim
