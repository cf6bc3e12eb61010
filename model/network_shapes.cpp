#include "network_shapes.hpp"

#include <charconv>
#include <system_error>

namespace pwsim {

namespace {

// `t` split at `sep`.
std::vector<std::string> split(const std::string& t, char sep) {
  std::vector<std::string> part;
  for (size_t i = 0;;) {
    const size_t j = t.find(sep, i);
    part.push_back(t.substr(i, j == std::string::npos ? std::string::npos : j - i));
    if (j == std::string::npos)
      break;
    i = j + 1;
  }
  return part;
}

// A comma list of integers from lo to hi, or nothing.
std::optional<std::vector<uint32_t>> int_list(const std::string& t, uint32_t lo, uint32_t hi) {
  std::vector<uint32_t> out;
  for (const auto& item : split(t, ',')) {
    uint32_t v = 0;
    const auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
    if (item.empty() || ec != std::errc() || ptr != item.data() + item.size() || v < lo || v > hi)
      return std::nullopt;
    out.push_back(v);
  }
  return out;
}

} // namespace

// (network_shapes.hpp)
std::optional<std::array<uint32_t, 3>> parse_torus_dims(const std::string& t) {
  std::array<uint32_t, 3> dims{0, 0, 0};
  size_t i = 0;
  for (int k = 0; k < 3; ++k) {
    const size_t j = k < 2 ? t.find(',', i) : t.size();
    uint32_t v = 0;
    const char* b = t.data() + i;
    const char* e = t.data() + (j == std::string::npos ? t.size() : j);
    const auto [ptr, ec] = std::from_chars(b, e, v);
    if (j == std::string::npos || ec != std::errc() || ptr != e || v < 2 || v > 1024)
      return std::nullopt;
    dims[k] = v;
    i = j + 1;
  }
  return dims;
}

// fat_tree_parameters: LEVELS;DOWN;UP;COUNT, LEVELS from 1 to 8, each list
// LEVELS integers from 1 to 64. The DOWN list, or nothing if it is not.
std::optional<std::vector<uint32_t>> parse_fat_tree_down(const std::string& t) {
  std::vector<std::string> part;
  for (size_t i = 0;;) {
    const size_t j = t.find(';', i);
    part.push_back(t.substr(i, j == std::string::npos ? std::string::npos : j - i));
    if (j == std::string::npos)
      break;
    i = j + 1;
  }
  uint32_t levels = 0;
  if (part.size() != 4 || std::from_chars(part[0].data(), part[0].data() + part[0].size(), levels).ptr !=
                              part[0].data() + part[0].size() || levels < 1 || levels > 8)
    return std::nullopt;
  std::array<std::vector<uint32_t>, 3> lists;
  for (int k = 0; k < 3; ++k) {
    const std::string& l = part[k + 1];
    for (size_t i = 0;;) {
      const size_t j = l.find(',', i);
      const char* b = l.data() + i;
      const char* e = l.data() + (j == std::string::npos ? l.size() : j);
      uint32_t v = 0;
      const auto [ptr, ec] = std::from_chars(b, e, v);
      if (ec != std::errc() || ptr != e || v < 1 || v > 64)
        return std::nullopt;
      lists[k].push_back(v);
      if (j == std::string::npos)
        break;
      i = j + 1;
    }
    if (lists[k].size() != levels)
      return std::nullopt;
  }
  return lists[0];
}

std::optional<std::array<uint32_t, 4>> parse_dragonfly_shape(const std::string& t) {
  const auto part = split(t, ';');
  if (part.size() != 4)
    return std::nullopt;
  std::array<uint32_t, 4> shape{0, 0, 0, 0};
  for (size_t k = 0; k < 4; ++k) {
    const auto v = int_list(part[k], 1, 1024);
    if (!v || v->size() != (k < 3 ? 2u : 1u))
      return std::nullopt;
    shape[k] = v->front();
  }
  return shape;
}

} // namespace pwsim
