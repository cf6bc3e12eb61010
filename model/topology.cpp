#include "topology.hpp"

namespace pwsim {

namespace {
constexpr std::array<std::string_view, 8> names{"N", "NE", "E", "SE", "S", "SW", "W", "NW"};
constexpr std::array<int, 8> drow{-1, -1, 0, 1, 1, 1, 0, -1};
constexpr std::array<int, 8> dcol{0, 1, 1, 1, 0, -1, -1, -1};
} // namespace

std::string_view dir_name(Dir d) { return names[static_cast<size_t>(d)]; }

int dir_drow(Dir d) { return drow[static_cast<size_t>(d)]; }
int dir_dcol(Dir d) { return dcol[static_cast<size_t>(d)]; }

uint32_t Topology::neighbour(uint32_t p, Dir d, uint32_t distance) const {
  const auto wrap = [](int64_t v, uint32_t n) {
    const int64_t m = static_cast<int64_t>(n);
    return static_cast<uint32_t>(((v % m) + m) % m);
  };
  const int64_t k = distance;
  return pe(wrap(static_cast<int64_t>(row(p)) + dir_drow(d) * k, rows),
            wrap(static_cast<int64_t>(col(p)) + dir_dcol(d) * k, cols));
}

ClusterIndex::ClusterIndex(const Topology& t)
    : channels_(t.channel_count()), cluster_(t.pe_count()), slot_(t.pe_count()) {
  for (uint32_t pe = 0; pe < t.pe_count(); ++pe) {
    cluster_[pe] = t.cluster_of(pe);
    slot_[pe] = t.slot_in_cluster(pe);
  }
}

} // namespace pwsim
