// The fast fidelity's record of phase durations (docs/model.md, "Timed
// once"): the machine is in lock-step, so every phase starts on an empty
// network and idle PEs, and its duration depends only on what it starts
// (the link classes and bytes of its representative flows, the speeds and
// cycles of its executions). SimGrid times each distinct phase the first
// time; a phase met again takes the duration SimGrid gave it. Internal to
// model/.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace pwsim {

class PhaseMemo {
public:
  // What keys a phase: its kind, then its parts (key_word for a double).
  enum Kind : uint64_t { xnet = 1, router = 2, pe_compute = 3, acu_compute = 4 };
  static uint64_t key_word(double v) { return std::bit_cast<uint64_t>(v); }

  // Starts the key of the next phase.
  std::vector<uint64_t>& begin(Kind k) {
    key_.clear();
    key_.push_back(k);
    return key_;
  }
  // The duration SimGrid gave the phase now keyed, or nullptr.
  const double* find() const {
    const auto it = seen_.find(key_);
    return it == seen_.end() ? nullptr : &it->second;
  }
  // Keeps the duration of the phase now keyed (up to `capacity` phases;
  // past it a new phase is timed by SimGrid every time).
  void keep(double duration_s) {
    if (seen_.size() < capacity)
      seen_.emplace(key_, duration_s);
  }
  static constexpr size_t capacity = size_t{1} << 16; // a few MB at most

private:
  struct Hash {
    size_t operator()(const std::vector<uint64_t>& k) const {
      uint64_t h = 0x9e3779b97f4a7c15ULL;
      for (uint64_t w : k)
        h = (h ^ w) * 0x100000001b3ULL + (h >> 29);
      return static_cast<size_t>(h);
    }
  };
  std::vector<uint64_t> key_;
  std::unordered_map<std::vector<uint64_t>, double, Hash> seen_;
};

} // namespace pwsim
