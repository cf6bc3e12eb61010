#include "run_result.hpp"

#include <algorithm>
#include <numeric>

namespace pwsim {

namespace {

uint32_t largest(const std::vector<uint32_t>& v) { return v.empty() ? 0u : *std::max_element(v.begin(), v.end()); }

const std::vector<uint32_t> no_counts;

} // namespace

uint64_t RunResult::nodes_total() const {
  if (platform.mimd) {
    const auto& before = mimd.nodes.nodes_per_pe_before;
    return octree_variant() ? std::accumulate(before.begin(), before.end(), uint64_t{0}) : mimd.items_total;
  }
  return octree_variant() ? octree.nodes_total : volume_voxels;
}

uint32_t RunResult::max_nodes_per_pe() const {
  if (platform.mimd)
    return largest(mimd.items_done);
  return octree_variant() ? octree.max_per_pe_after : layout.voxels_per_pe();
}

uint32_t RunResult::max_nodes_per_pe_before() const {
  if (platform.mimd) // variant 0: nothing moves
    return mimd.nodes.nodes_per_pe_before.empty() ? max_nodes_per_pe() : largest(mimd.nodes.nodes_per_pe_before);
  return octree_variant() ? octree.max_per_pe_before : layout.voxels_per_pe();
}

uint64_t RunResult::balancing_transfers() const {
  return platform.mimd ? mimd.balance_messages + mimd.steals : octree.balance.transfers;
}

uint64_t RunResult::balancing_nodes_moved() const {
  return platform.mimd ? mimd.nodes_moved + mimd.items_stolen : octree.balance.nodes_moved;
}

uint64_t RunResult::balancing_bytes() const {
  return platform.mimd ? mimd.balance_bytes + mimd.steal_bytes : octree.balance.bytes;
}

double RunResult::balancing_s() const {
  if (platform.mimd) // stealing happens inside the rotation; only static balancing is timed apart
    return balancing() == Balancing::dynamic ? 0.0 : mimd.static_balance_s;
  return octree.balance.time_s;
}

const std::vector<uint32_t>& RunResult::nodes_per_pe_before() const {
  if (platform.mimd)
    return mimd.nodes.nodes_per_pe_before;
  return octree_variant() ? octree.nodes_per_pe_before : no_counts;
}

const std::vector<uint32_t>& RunResult::nodes_per_pe_after() const {
  if (platform.mimd)
    return mimd.items_done;
  return octree_variant() ? octree.nodes_per_pe_after : no_counts;
}

} // namespace pwsim
