// Pictures for the paper's figures, written with OpenImageIO: a heat map
// of a per-PE quantity over the PE grid (Figure 4.1) and an amplified
// difference image (Figure 4.2).
#pragma once

#include <string>
#include <vector>

#include "image.hpp"
#include "layout.hpp"

namespace pwsim {

// values[pe] on the rows x cols grid, each PE drawn as a scale x scale
// square, black (0) to white (max_value) through a blue-red ramp; the
// scale's maximum is max_value (pass the same for before/after pairs).
void write_heat_map(const PeGrid& t, const std::vector<uint32_t>& values, uint32_t max_value, uint32_t scale,
                    const std::string& path);

// |a - b| on the C channel, multiplied by `gain`, as an 8-bit PNG.
void write_difference(const Image& a, const Image& b, double gain, const std::string& path);

} // namespace pwsim
