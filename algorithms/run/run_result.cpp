#include "run_result.hpp"

#include "family.hpp"

namespace pwsim {

uint64_t RunResult::nodes_total() const { return family->nodes_total(*this); }
uint32_t RunResult::max_nodes_per_pe() const { return family->max_nodes_per_pe(*this); }
uint32_t RunResult::max_nodes_per_pe_before() const { return family->max_nodes_per_pe_before(*this); }
uint64_t RunResult::balancing_transfers() const { return family->balancing(*this).transfers; }
uint64_t RunResult::balancing_nodes_moved() const { return family->balancing(*this).nodes_moved; }
uint64_t RunResult::balancing_bytes() const { return family->balancing(*this).bytes; }
double RunResult::balancing_s() const { return family->balancing(*this).time_s; }
const std::vector<uint32_t>& RunResult::nodes_per_pe_before() const { return family->nodes_per_pe_before(*this); }
const std::vector<uint32_t>& RunResult::nodes_per_pe_after() const { return family->nodes_per_pe_after(*this); }

} // namespace pwsim
