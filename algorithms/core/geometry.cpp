#include "geometry.hpp"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <numbers>

namespace pwsim {

namespace {

// cos and sin of an angle in degrees, exact at multiples of 90.
std::pair<double, double> cos_sin_deg(double deg) {
  const double r = std::fmod(deg, 360.0);
  const double a = r < 0 ? r + 360.0 : r;
  if (a == 0)
    return {1, 0};
  if (a == 90)
    return {0, 1};
  if (a == 180)
    return {-1, 0};
  if (a == 270)
    return {0, -1};
  const double rad = a * std::numbers::pi / 180.0;
  return {std::cos(rad), std::sin(rad)};
}

Mat3 mul(const Mat3& a, const Mat3& b) {
  Mat3 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        r[i][j] += a[i][k] * b[k][j];
  return r;
}

// One rounded shear: coordinate u += round(k * (v - cv)).
struct Shear {
  int u, v;
  double k;
};

// Shears and flips for a rotation by `deg` in the plane (u, v) with
// [u'; v'] = [[cos, -sin], [sin, cos]] [u; v] (about the centre).
void planar_rotation(int u, int v, double deg, std::vector<Shear>& shears, std::vector<int>& flips_before) {
  double a = std::remainder(deg, 360.0); // (-180, 180]
  if (std::fabs(a) > 90) {
    // An exact 180-degree turn of the centred lattice, then the rest.
    flips_before.push_back(static_cast<int>(shears.size()) * 8 + u * 3 + v);
    a -= a > 0 ? 180 : -180;
  }
  if (a == 0)
    return;
  const double rad = a * std::numbers::pi / 180.0;
  const double t = -std::tan(rad / 2);
  const double s = std::sin(rad);
  shears.push_back({u, v, t});
  shears.push_back({v, u, s});
  shears.push_back({u, v, t});
}

} // namespace

Mat3 rotation_matrix(const Vec3& angles_deg) {
  const auto [cx, sx] = cos_sin_deg(angles_deg[0]);
  const auto [cy, sy] = cos_sin_deg(angles_deg[1]);
  const auto [cz, sz] = cos_sin_deg(angles_deg[2]);
  const Mat3 rx{{{1, 0, 0}, {0, cx, -sx}, {0, sx, cx}}};
  const Mat3 ry{{{cy, 0, sy}, {0, 1, 0}, {-sy, 0, cy}}};
  const Mat3 rz{{{cz, -sz, 0}, {sz, cz, 0}, {0, 0, 1}}};
  return mul(rz, mul(ry, rx));
}

Mat3 transpose(const Mat3& m) {
  Mat3 t{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      t[i][j] = m[j][i];
  return t;
}

Vec3 volume_centre(const Dims& d) { return {(d[0] - 1) / 2.0, (d[1] - 1) / 2.0, (d[2] - 1) / 2.0}; }

Vec3 backward_map(const Mat3& r, const Vec3& c, const Vec3& s) {
  const Vec3 d{s[0] - c[0], s[1] - c[1], s[2] - c[2]};
  Vec3 p{};
  for (int i = 0; i < 3; ++i)
    p[i] = r[0][i] * d[0] + r[1][i] * d[1] + r[2][i] * d[2] + c[i];
  return p;
}

namespace {

// One step of the assignment's chain: a 180-degree flip of the plane
// (u, v), or the rounded shear u += round(k * v).
struct ChainStep {
  bool flip;
  int u, v;
  double k;
};

// The chain: Rx acts in (y, z), Ry in (z, x), Rz in (x, y); applied to q
// in that order since R = Rz Ry Rx.
std::vector<ChainStep> shear_chain(const Vec3& angles_deg) {
  std::vector<ChainStep> chain;
  const std::array<std::array<int, 2>, 3> planes{{{1, 2}, {2, 0}, {0, 1}}};
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<Shear> sh;
    std::vector<int> flips;
    planar_rotation(planes[axis][0], planes[axis][1], angles_deg[axis], sh, flips);
    if (!flips.empty())
      chain.push_back({true, planes[axis][0], planes[axis][1], 0});
    for (const auto& s : sh)
      chain.push_back({false, s.u, s.v, s.k});
  }
  return chain;
}

// The chain over one row of voxels at once, in twice the centred
// coordinates (t[axis][x]): each voxel's arithmetic is the same as alone,
// and the row's voxels are independent, so their steps overlap.
void apply_chain(const std::vector<ChainStep>& chain, std::array<std::vector<int64_t>, 3>& t) {
  const size_t n = t[0].size();
  for (const auto& st : chain) {
    int64_t* u = t[static_cast<size_t>(st.u)].data();
    int64_t* v = t[static_cast<size_t>(st.v)].data();
    if (st.flip) {
      for (size_t x = 0; x < n; ++x) {
        u[x] = -u[x];
        v[x] = -v[x];
      }
      continue;
    }
    // u += round(k * v) in centred units; in doubled units the step is
    // 2 * round(k * t_v / 2), which keeps t_u's parity. (|k t_v / 2| is
    // below 2^32: round_half_away is exact there.)
    for (size_t x = 0; x < n; ++x)
      u[x] += 2 * round_half_away(st.k * static_cast<double>(v[x]) / 2.0);
  }
}

// The slabs [z0, z1) of make_assignment: each voxel's screen-space point,
// where it is in the volume, marked in `hit`. Returns the largest
// displacement seen when measured, else 0.
double assign_slabs(const Dims& d, const std::vector<ChainStep>& chain, const Mat3& r, const Vec3& c, uint32_t z0,
                    uint32_t z1, bool measure_displacement, std::vector<uint32_t>& ss_of_voxel,
                    std::vector<uint8_t>& hit) {
  double most = 0;
  std::array<std::vector<int64_t>, 3> t;
  for (auto& axis : t)
    axis.resize(d[0]);
  for (uint32_t z = z0; z < z1; ++z)
    for (uint32_t y = 0; y < d[1]; ++y) {
      for (uint32_t x = 0; x < d[0]; ++x) {
        t[0][x] = 2 * int64_t{x} - (d[0] - 1);
        t[1][x] = 2 * int64_t{y} - (d[1] - 1);
        t[2][x] = 2 * int64_t{z} - (d[2] - 1);
      }
      apply_chain(chain, t);
      for (uint32_t x = 0; x < d[0]; ++x) {
        const uint64_t q = linear_index(d, x, y, z);
        bool inside = true;
        std::array<uint32_t, 3> s{};
        for (size_t i = 0; i < 3; ++i) {
          const int64_t v = (t[i][x] + (d[i] - 1)) / 2;
          if (v < 0 || v >= d[i])
            inside = false;
          else
            s[i] = static_cast<uint32_t>(v);
        }
        if (!inside)
          continue; // left over: paired below
        const uint64_t si = linear_index(d, s[0], s[1], s[2]);
        ss_of_voxel[q] = static_cast<uint32_t>(si);
        hit[si] = 1;
        if (!measure_displacement)
          continue;
        const Vec3 p = backward_map(r, c, {double(s[0]), double(s[1]), double(s[2])});
        most = std::max({most, std::fabs(p[0] - x), std::fabs(p[1] - y), std::fabs(p[2] - z)});
      }
    }
  return most;
}

} // namespace

Assignment make_assignment(const Dims& d, const Vec3& angles_deg, bool measure_displacement, HostTeam* team) {
  const std::vector<ChainStep> chain = shear_chain(angles_deg);
  // Twice the centred coordinate (2x - (N-1)) is an integer: work in it so
  // the 180-degree flip (x -> N-1-x) is exact and rounding is symmetric.
  const uint64_t n = uint64_t{d[0]} * d[1] * d[2];
  Assignment a;
  a.ss_of_voxel.assign(n, UINT32_MAX);
  std::vector<uint8_t> hit(n, 0);
  const Mat3 r = rotation_matrix(angles_deg);
  const Vec3 c = volume_centre(d);
  // In slabs of z, a team's parts: the shears keep each coordinate's parity
  // (apply_chain), so they are a one-to-one map of the lattice, and no two
  // voxels' points (nor two parts' writes to `hit`) are the same.
  std::mutex most;
  for_slabs(team, d[2], uint64_t{d[0]} * d[1], [&](size_t z0, size_t z1) {
    const double displacement = assign_slabs(d, chain, r, c, static_cast<uint32_t>(z0), static_cast<uint32_t>(z1),
                                             measure_displacement, a.ss_of_voxel, hit);
    const std::lock_guard lock(most);
    a.max_displacement = std::max(a.max_displacement, displacement);
  });
  // The leftover voxels (still UINT32_MAX) and the orphan points, each in
  // index order, are paired.
  uint64_t q = 0;
  for (uint64_t s = 0; s < n; ++s)
    if (!hit[s]) {
      while (a.ss_of_voxel[q] != UINT32_MAX)
        ++q;
      a.ss_of_voxel[q++] = static_cast<uint32_t>(s);
      ++a.paired;
    }
  return a;
}


} // namespace pwsim
