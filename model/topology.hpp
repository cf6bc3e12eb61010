// The PE grid, its X-net neighbourhood and its router clusters: pure
// geometry, no SimGrid. PE index = row * cols + col; row 0 is the top row,
// N is towards row 0, E towards higher columns; both axes wrap around.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace pwsim {

enum class Dir : uint8_t { N, NE, E, SE, S, SW, W, NW };
inline constexpr std::array<Dir, 8> all_dirs{Dir::N, Dir::NE, Dir::E, Dir::SE,
                                             Dir::S, Dir::SW, Dir::W, Dir::NW};

std::string_view dir_name(Dir d);
int dir_drow(Dir d);
int dir_dcol(Dir d);

struct Topology {
  uint32_t rows = 0, cols = 0;                 // PE grid
  uint32_t cluster_rows = 0, cluster_cols = 0; // one router channel per block

  uint32_t pe_count() const { return rows * cols; }
  uint32_t row(uint32_t pe) const { return pe / cols; }
  uint32_t col(uint32_t pe) const { return pe % cols; }
  uint32_t pe(uint32_t r, uint32_t c) const { return r * cols + c; }
  uint32_t channel_count() const { return (rows / cluster_rows) * (cols / cluster_cols); }
  uint32_t pes_per_cluster() const { return cluster_rows * cluster_cols; }
  // The router cluster (= channel) a PE belongs to.
  uint32_t cluster_of(uint32_t pe) const {
    return (row(pe) / cluster_rows) * (cols / cluster_cols) + col(pe) / cluster_cols;
  }
  // Position of a PE inside its cluster, 0 .. pes_per_cluster()-1: the order
  // in which the cluster's channel serves its PEs.
  uint32_t slot_in_cluster(uint32_t pe) const {
    return (row(pe) % cluster_rows) * cluster_cols + col(pe) % cluster_cols;
  }
  // The PE at a slot of a cluster (inverse of cluster_of + slot_in_cluster).
  uint32_t pe_of_slot(uint32_t cluster, uint32_t slot) const {
    const uint32_t clusters_per_row = cols / cluster_cols;
    const uint32_t r = (cluster / clusters_per_row) * cluster_rows + slot / cluster_cols;
    const uint32_t c = (cluster % clusters_per_row) * cluster_cols + slot % cluster_cols;
    return pe(r, c);
  }
  // The PE `distance` X-net hops away in direction d (torus wrap-around).
  uint32_t neighbour(uint32_t pe, Dir d, uint32_t distance = 1) const;
};

// Topology::cluster_of and slot_in_cluster of every PE, looked up: the
// router's arithmetic per message (each is four divisions), made once per
// machine. The same numbers as the Topology's.
class ClusterIndex {
public:
  ClusterIndex() = default;
  explicit ClusterIndex(const Topology& t);
  uint32_t channel_count() const { return channels_; }
  uint32_t cluster_of(uint32_t pe) const { return cluster_[pe]; }
  uint32_t slot_in_cluster(uint32_t pe) const { return slot_[pe]; }

private:
  uint32_t channels_ = 0;
  std::vector<uint32_t> cluster_, slot_;
};

} // namespace pwsim
