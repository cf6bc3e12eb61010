#include "figures.hpp"

#include <algorithm>
#include <cmath>

#include "errors.hpp"
#include "image_files.hpp"

namespace pwsim {

namespace {

void write_rgb(const std::string& path, int w, int h, const std::vector<uint8_t>& px, int channels) {
  const std::string err = image_files().write_u8(path, w, h, channels, px.data());
  if (!err.empty())
    throw InputError("cannot write '" + path + "': " + err);
}

} // namespace

void write_heat_map(const PeGrid& t, const std::vector<uint32_t>& values, uint32_t max_value, uint32_t scale,
                    const std::string& path) {
  const int w = static_cast<int>(t.cols * scale), h = static_cast<int>(t.rows * scale);
  std::vector<uint8_t> px(size_t(w) * h * 3);
  for (uint32_t p = 0; p < t.pe_count(); ++p) {
    const double f = max_value ? std::min(1.0, double(values[p]) / max_value) : 0.0;
    // 0: black; then dark blue -> red -> yellow -> white.
    const double r = std::clamp(3 * f - 0.5, 0.0, 1.0), g = std::clamp(3 * f - 1.5, 0.0, 1.0),
                 b = values[p] == 0 ? 0.0 : std::clamp(0.4 + 1.2 * f - std::max(0.0, 3 * f - 1.5), 0.0, 1.0);
    for (uint32_t y = 0; y < scale; ++y)
      for (uint32_t x = 0; x < scale; ++x) {
        const size_t i = (size_t(t.row(p) * scale + y) * w + t.col(p) * scale + x) * 3;
        px[i] = static_cast<uint8_t>(std::lround(255 * r));
        px[i + 1] = static_cast<uint8_t>(std::lround(255 * g));
        px[i + 2] = static_cast<uint8_t>(std::lround(255 * b));
      }
  }
  write_rgb(path, w, h, px, 3);
}

void write_difference(const Image& a, const Image& b, double gain, const std::string& path) {
  const int w = static_cast<int>(a.width()), h = static_cast<int>(a.height());
  std::vector<uint8_t> px(size_t(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      px[size_t(y) * w + x] = static_cast<uint8_t>(
          std::lround(std::min(255.0, 255.0 * gain * std::fabs(double(a.c(x, y)) - b.c(x, y)))));
  write_rgb(path, w, h, px, 1);
}

} // namespace pwsim
