#include "classify.hpp"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstddef>

namespace pwsim {

double TransferFunction::operator()(double value) const {
  if (points.empty())
    return 0;
  if (value <= points.front().first)
    return points.front().second;
  if (value >= points.back().first)
    return points.back().second;
  const auto it = std::upper_bound(points.begin(), points.end(), value,
                                   [](double v, const std::pair<double, double>& p) { return v < p.first; });
  const auto& [x1, y1] = *it;
  const auto& [x0, y0] = *(it - 1);
  if (x1 == x0)
    return y1;
  return y0 + (y1 - y0) * (value - x0) / (x1 - x0);
}

namespace {

Vec3 unit(const Vec3& v) {
  const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  return {v[0] / n, v[1] / n, v[2] / n};
}

// The Lambert factor of gradient g (|g| = gn > 0): ambient + diffuse sum_l
// I_l max(0, n . L_l) with n = -g / |g|.
struct Lambert {
  double ambient, diffuse;
  std::vector<Vec3> dirs;
  std::vector<double> power;
  explicit Lambert(const Shading& s) : ambient(s.ambient), diffuse(s.diffuse) {
    for (const auto& l : s.lights) {
      dirs.push_back(unit(l.direction));
      power.push_back(l.intensity);
    }
  }
  double operator()(const Vec3& g, double gn) const {
    double lit = ambient;
    for (size_t l = 0; l < dirs.size(); ++l) {
      const double ndl = -(g[0] * dirs[l][0] + g[1] * dirs[l][1] + g[2] * dirs[l][2]) / gn;
      lit += diffuse * power[l] * std::max(0.0, ndl);
    }
    return lit;
  }
};

// The lighting table of table shading: one factor per normal index, the
// last entry for a zero gradient (ambient only).
std::vector<double> lighting_table(const Shading& s, const Lambert& lambert) {
  const uint32_t side = 1u << (s.normal_bits / 2);
  std::vector<double> t(s.table_entries());
  for (uint32_t k = 0; k + 1 < t.size(); ++k) {
    const Vec3 n = normal_of_index(k, side);
    t[k] = lambert({-n[0], -n[1], -n[2]}, 1.0);
  }
  t.back() = s.ambient;
  return t;
}

// Central-difference gradient of the voxel value at (x, y, z), edges clamped.
Vec3 gradient(const Volume& v, uint32_t x, uint32_t y, uint32_t z) {
  const auto& d = v.dims;
  const auto val = [&](int64_t a, int64_t b, int64_t c) {
    a = std::clamp<int64_t>(a, 0, d[0] - 1);
    b = std::clamp<int64_t>(b, 0, d[1] - 1);
    c = std::clamp<int64_t>(c, 0, d[2] - 1);
    return static_cast<double>(v.at(static_cast<uint32_t>(a), static_cast<uint32_t>(b), static_cast<uint32_t>(c)));
  };
  return {(val(x + 1, y, z) - val(int64_t{x} - 1, y, z)) / 2, (val(x, y + 1, z) - val(x, int64_t{y} - 1, z)) / 2,
          (val(x, y, z + 1) - val(x, y, int64_t{z} - 1)) / 2};
}

// One slab of z: each voxel's intensity times its lighting.
void shade_slab(const Volume& v, const Shading& s, const Lambert& lambert, const std::vector<double>& table,
                uint32_t side, uint32_t z, Classified& c) {
  const auto& d = v.dims;
  for (uint32_t y = 0; y < d[1]; ++y)
    for (uint32_t x = 0; x < d[0]; ++x) {
      const Vec3 g = gradient(v, x, y, z);
      const double gn = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
      double lit = s.ambient;
      if (s.table())
        lit = gn > 0 ? table[normal_index({-g[0] / gn, -g[1] / gn, -g[2] / gn}, side)] : table.back();
      else if (gn > 0)
        lit = lambert(g, gn);
      const uint64_t i = linear_index(d, x, y, z);
      c.intensity[i] = static_cast<float>(c.intensity[i] * lit);
    }
}

// In slabs of z, a team's parts.
void shade(const Volume& v, const Shading& s, Classified& c, HostTeam* team) {
  const Lambert lambert(s);
  const std::vector<double> table = s.table() ? lighting_table(s, lambert) : std::vector<double>{};
  const uint32_t side = 1u << (s.normal_bits / 2);
  const auto& d = v.dims;
  for_slabs(team, d[2], uint64_t{d[0]} * d[1], [&](size_t z0, size_t z1) {
    for (auto z = static_cast<uint32_t>(z0); z < z1; ++z)
      shade_slab(v, s, lambert, table, side, z, c);
  });
}

// Whether every value is a whole number in 0..255.
bool byte_valued(const Volume& v, HostTeam* team) {
  std::atomic<bool> yes{true}; // cleared by any part that finds a voxel that is not
  for_parts(team, v.size(), kHostPartLeast, [&](size_t lo, size_t hi) {
    const float* values = v.v.data();
    if (!std::all_of(values + lo, values + hi, [](float x) { return x >= 0 && x <= 255 && x == std::floor(x); }))
      yes.store(false, std::memory_order_relaxed);
  });
  return yes.load();
}

// Classified::code_* of an unshaded byte-valued volume: the pair of each
// value as classify's pass computes it (the same expressions of the same
// float), so that code_*[code[i]] is the pair of voxel i bit for bit.
void add_code_tables(const TransferFunction& opacity, const TransferFunction& intensity, Classified& c) {
  for (int b = 0; b < 256; ++b) {
    const float value = static_cast<float>(b);
    c.code_opacity[size_t(b)] = static_cast<float>(opacity(value));
    c.code_intensity[size_t(b)] = static_cast<float>(intensity(value));
  }
}

// Classified::code: each voxel's value as a byte.
void add_codes(const Volume& v, Classified& c, HostTeam* team) {
  c.code.resize(v.size());
  for_parts(team, v.size(), kHostPartLeast, [&](size_t lo, size_t hi) {
    for (size_t i = lo; i < hi; ++i)
      c.code[i] = static_cast<uint8_t>(v.v[i]);
  });
}

} // namespace

bool volume_byte_valued(const Volume& v, HostTeam* team) { return byte_valued(v, team); }

uint32_t normal_index(const Vec3& n, uint32_t side) {
  // Octahedral map: project onto |x| + |y| + |z| = 1, fold the lower half
  // over the upper, then cells of the square [-1, 1]^2.
  const double l1 = std::abs(n[0]) + std::abs(n[1]) + std::abs(n[2]);
  double u = n[0] / l1, w = n[1] / l1;
  if (n[2] < 0) {
    const double fu = (1 - std::abs(w)) * (u >= 0 ? 1 : -1), fw = (1 - std::abs(u)) * (w >= 0 ? 1 : -1);
    u = fu;
    w = fw;
  }
  const auto cell = [side](double t) {
    return std::min<uint32_t>(side - 1, static_cast<uint32_t>(std::max(0.0, (t + 1) / 2 * side)));
  };
  return cell(w) * side + cell(u);
}

Vec3 normal_of_index(uint32_t index, uint32_t side) {
  const double u = (index % side + 0.5) / side * 2 - 1, w = (index / side + 0.5) / side * 2 - 1;
  const double z = 1 - std::abs(u) - std::abs(w);
  Vec3 n{u, w, z};
  if (z < 0) {
    n[0] = (1 - std::abs(w)) * (u >= 0 ? 1 : -1);
    n[1] = (1 - std::abs(u)) * (w >= 0 ? 1 : -1);
  }
  return unit(n);
}

int Classified::code_of_zero() const {
  for (int b = 0; b < 256; ++b)
    if (std::bit_cast<uint32_t>(code_opacity[size_t(b)]) == 0 && std::bit_cast<uint32_t>(code_intensity[size_t(b)]) == 0)
      return b;
  return -1;
}

Classified classify(const Volume& v, const TransferFunction& opacity, const TransferFunction& intensity,
                    const std::optional<Shading>& shading, HostTeam* team, ClassifyFor want) {
  Classified c;
  c.dims = v.dims;
  c.byte_valued = byte_valued(v, team);
  const bool coded = c.byte_valued && !shading;
  if (coded)
    add_code_tables(opacity, intensity, c);
  if (coded && want == ClassifyFor::codes_when_they_do && c.code_of_zero() >= 0) { // the codes do: no pairs
    add_codes(v, c, team);
    return c;
  }
  c.opacity.resize(v.size());
  c.intensity.resize(v.size());
  for_parts(team, v.size(), kHostPartLeast, [&](size_t lo, size_t hi) {
    for (size_t i = lo; i < hi; ++i) {
      c.opacity[i] = static_cast<float>(opacity(v.v[i]));
      c.intensity[i] = static_cast<float>(intensity(v.v[i]));
    }
  });
  if (shading)
    shade(v, *shading, c, team);
  if (coded)
    add_codes(v, c, team);
  return c;
}

} // namespace pwsim
