// The order in which each PE visits its virtual processors (VPs).
//
// In a VP step every PE sends one sample. The messages of a frame form a
// bipartite multigraph (source PE -> destination PE) in which every PE
// sends V and receives V messages (the assignment is a permutation and
// every PE owns V screen-space points). Edge-colouring it with V colours
// (Konig: a regular bipartite multigraph decomposes into perfect matchings)
// gives each PE one message per step, each PE receiving one: every step is
// a permutation of the PEs, free of destination-PE conflicts. For V a
// power of two the colouring is the Euler split (Gabow 1976): alternate the
// edges of closed walks into two halves, each V/2-regular, and recurse.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

namespace pwsim {

// colour[e] in [0, degree) for every edge (left, right); empty when the
// multigraph is not `degree`-regular or degree is not a power of two.
// `edges` is taken by value: a caller done with its
// list moves it in, and its memory is freed before the colouring's own.
// Up to `threads` threads split independent halves at once; the colours
// are the same for any number.
std::vector<uint32_t> edge_colour_regular_bipartite(uint32_t left, uint32_t right,
                                                    std::vector<std::pair<uint32_t, uint32_t>> edges,
                                                    uint32_t degree, unsigned threads = 1);

} // namespace pwsim
