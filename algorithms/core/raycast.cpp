#include "raycast.hpp"

#include <chrono>
#include <cmath>

#include "sampling.hpp"

namespace pwsim {

namespace {

double fetch(const Classified& c, const std::vector<float>& f, int64_t x, int64_t y, int64_t z) {
  if (x < 0 || y < 0 || z < 0 || x >= c.dims[0] || y >= c.dims[1] || z >= c.dims[2])
    return 0; // trilinear: only reached with weight 0, at p on the far faces; tricubic: the zero padding
  return f[linear_index(c.dims, static_cast<uint32_t>(x), static_cast<uint32_t>(y), static_cast<uint32_t>(z))];
}

// The tricubic sample at p, through the machine programs' own weights
// (interpolate): the taps read from the volume, 0 outside it.
Voxel2 tricubic_at(const Classified& c, double px, double py, double pz) {
  SamplePoint sp;
  sp.inside = true;
  const std::array<double, 3> p{px, py, pz};
  for (int k = 0; k < 3; ++k) {
    const double b = std::floor(p[k]);
    sp.base[k] = static_cast<int64_t>(b);
    sp.frac[k] = p[k] - b;
  }
  std::array<Voxel2, max_taps> taps{};
  for (int k = 0; k < tap_count(Filter::tricubic); ++k) {
    const auto q = tap_voxel(sp, Filter::tricubic, k);
    taps[k] = {static_cast<float>(fetch(c, c.opacity, q[0], q[1], q[2])),
               static_cast<float>(fetch(c, c.intensity, q[0], q[1], q[2]))};
  }
  return interpolate(sp, taps, Filter::tricubic);
}

} // namespace

Image raycast(const Classified& c, const Vec3& view_deg, const std::string& filter, RaycastStats* stats,
              double termination) {
  const auto t0 = std::chrono::steady_clock::now();
  const Mat3 r = rotation_matrix(view_deg);
  const Vec3 ctr = volume_centre(c.dims);
  const bool nearest = filter == "nearest", tricubic = filter == "tricubic";
  Image img(c.dims[0], c.dims[1]);
  uint64_t samples = 0;
  for (uint32_t y = 0; y < c.dims[1]; ++y)
    for (uint32_t x = 0; x < c.dims[0]; ++x) {
      double C = 0, A = 0;
      for (uint32_t z = 0; z < c.dims[2]; ++z) {
        if (termination < 1.0 && A >= termination)
          break;
        // p = R^T (s - c) + c
        const double dx = x - ctr[0], dy = y - ctr[1], dz = z - ctr[2];
        const double px = r[0][0] * dx + r[1][0] * dy + r[2][0] * dz + ctr[0];
        const double py = r[0][1] * dx + r[1][1] * dy + r[2][1] * dz + ctr[1];
        const double pz = r[0][2] * dx + r[1][2] * dy + r[2][2] * dz + ctr[2];
        ++samples;
        if (px < 0 || py < 0 || pz < 0 || px > c.dims[0] - 1 || py > c.dims[1] - 1 || pz > c.dims[2] - 1)
          continue;
        double a, i;
        if (tricubic) {
          const Voxel2 v = tricubic_at(c, px, py, pz);
          a = v.a;
          i = v.i;
        } else if (nearest) {
          const auto nx = static_cast<int64_t>(std::floor(px + 0.5)), ny = static_cast<int64_t>(std::floor(py + 0.5)),
                     nz = static_cast<int64_t>(std::floor(pz + 0.5));
          a = fetch(c, c.opacity, nx, ny, nz);
          i = fetch(c, c.intensity, nx, ny, nz);
        } else {
          const double fx = std::floor(px), fy = std::floor(py), fz = std::floor(pz);
          const double u = px - fx, v = py - fy, w = pz - fz;
          const auto x0 = static_cast<int64_t>(fx), y0 = static_cast<int64_t>(fy), z0 = static_cast<int64_t>(fz);
          a = 0;
          i = 0;
          for (int k = 0; k < 8; ++k) {
            const int bx = k & 1, by = (k >> 1) & 1, bz = (k >> 2) & 1;
            const double wt = (bx ? u : 1 - u) * (by ? v : 1 - v) * (bz ? w : 1 - w);
            if (wt == 0)
              continue;
            a += wt * fetch(c, c.opacity, x0 + bx, y0 + by, z0 + bz);
            i += wt * fetch(c, c.intensity, x0 + bx, y0 + by, z0 + bz);
          }
        }
        C += (1 - A) * a * i;
        A += (1 - A) * a;
      }
      img.set(x, y, static_cast<float>(C), static_cast<float>(A));
    }
  if (stats) {
    stats->samples = samples;
    stats->wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    stats->samples_per_s = stats->wall_s > 0 ? samples / stats->wall_s : 0;
  }
  return img;
}

} // namespace pwsim
