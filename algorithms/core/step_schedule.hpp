// The order in which each PE visits its virtual processors (VPs).
//
// In a VP step every PE sends one sample. The messages of a frame form a
// bipartite multigraph (source PE -> destination PE) in which every PE
// sends V and receives V messages (the assignment is a permutation and
// every PE owns V screen-space points). Edge-colouring it with V colours
// (Konig: a regular bipartite multigraph decomposes into perfect matchings)
// gives each PE one message per step, each PE receiving one: every step is
// a permutation of the PEs, free of destination-PE conflicts. For V a
// power of two the colouring is Gabow's (1976) Euler split of the
// multigraph's bundles (its parallel edges as one, with their count): each
// bundle gives half its edges to each half, the odd edges left over are
// oriented along the cycles of a pairing of each vertex's odd edges (left
// to right: the first half), and each half, V/2-regular, is split the same
// way down to matchings.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <stop_token>
#include <vector>

#include "host_team.hpp"

namespace pwsim {

// Thrown by host work that was asked to stop (a std::stop_token) before
// it was done: its caller no longer wants the result.
struct Stopped : std::runtime_error {
  Stopped() : std::runtime_error("stopped: the result is no longer wanted") {}
};

// The multigraph's edge e runs from left vertex e / degree to right vertex
// sinks[e] (left * degree edges, each left vertex's together). Returns
// colour[e] in [0, degree) for every edge; empty when the multigraph is not
// `degree`-regular, degree is not a power of two or there are more than
// 2^30 edges (a 1024^3 volume has 2^30). `sinks` is taken by
// value: a caller done with it moves it in, and the colours are returned
// in its memory. A bundle's edges, in the order of their places, take its
// colours in increasing order. `threads` threads colour it (this one and
// threads - 1 of its own); with a `team`, its halves are offered there, so
// that other threads may help too. The colours are the same for any
// number of threads. Throws Stopped, at the next split, once `stop` is
// requested.
std::vector<uint32_t> edge_colour_regular_bipartite(uint32_t left, uint32_t right, std::vector<uint32_t> sinks,
                                                    uint32_t degree, unsigned threads = 1,
                                                    std::stop_token stop = {}, HostTeam* team = nullptr);

} // namespace pwsim
