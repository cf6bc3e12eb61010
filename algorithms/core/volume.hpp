// Volumes: V[x][y][z] with x fastest (docs/conventions.md), values as float.
// The loaders and built-ins are in inputs/volume_io.hpp.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "geometry.hpp"

namespace pwsim {

struct Volume {
  Dims dims{0, 0, 0};
  std::vector<float> v;     // dims[0] * dims[1] * dims[2] values
  std::string source;       // what it was made from, for the report
  std::string resampling;   // how it was resampled, "" if not

  uint64_t size() const { return uint64_t{dims[0]} * dims[1] * dims[2]; }
  float at(uint32_t x, uint32_t y, uint32_t z) const { return v[linear_index(dims, x, y, z)]; }
};

} // namespace pwsim
