#include "classify.hpp"

#include <algorithm>
#include <cmath>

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

Classified classify(const Volume& v, const TransferFunction& opacity, const TransferFunction& intensity,
                    const std::optional<Shading>& shading) {
  Classified c;
  c.dims = v.dims;
  c.opacity.resize(v.size());
  c.intensity.resize(v.size());
  c.byte_valued = std::all_of(v.v.begin(), v.v.end(), [](float x) { return x >= 0 && x <= 255 && x == std::floor(x); });
  for (uint64_t i = 0; i < v.size(); ++i) {
    c.opacity[i] = static_cast<float>(opacity(v.v[i]));
    c.intensity[i] = static_cast<float>(intensity(v.v[i]));
  }
  if (!shading)
    return c;
  std::vector<Vec3> dirs;
  std::vector<double> power;
  for (const auto& l : shading->lights) {
    const double n = std::sqrt(l.direction[0] * l.direction[0] + l.direction[1] * l.direction[1] +
                               l.direction[2] * l.direction[2]);
    dirs.push_back({l.direction[0] / n, l.direction[1] / n, l.direction[2] / n});
    power.push_back(l.intensity);
  }
  const auto& d = v.dims;
  const auto val = [&](int64_t x, int64_t y, int64_t z) {
    x = std::clamp<int64_t>(x, 0, d[0] - 1);
    y = std::clamp<int64_t>(y, 0, d[1] - 1);
    z = std::clamp<int64_t>(z, 0, d[2] - 1);
    return static_cast<double>(v.at(static_cast<uint32_t>(x), static_cast<uint32_t>(y), static_cast<uint32_t>(z)));
  };
  for (uint32_t z = 0; z < d[2]; ++z)
    for (uint32_t y = 0; y < d[1]; ++y)
      for (uint32_t x = 0; x < d[0]; ++x) {
        const Vec3 g{(val(x + 1, y, z) - val(int64_t{x} - 1, y, z)) / 2, (val(x, y + 1, z) - val(x, int64_t{y} - 1, z)) / 2,
                     (val(x, y, z + 1) - val(x, y, int64_t{z} - 1)) / 2};
        const double gn = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
        double lit = shading->ambient;
        if (gn > 0)
          for (size_t l = 0; l < dirs.size(); ++l) {
            const double ndl = -(g[0] * dirs[l][0] + g[1] * dirs[l][1] + g[2] * dirs[l][2]) / gn;
            lit += shading->diffuse * power[l] * std::max(0.0, ndl);
          }
        const uint64_t i = linear_index(d, x, y, z);
        c.intensity[i] = static_cast<float>(c.intensity[i] * lit);
      }
  return c;
}

} // namespace pwsim
