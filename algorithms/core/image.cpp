#include "image.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <tuple>
#include <utility>

#include <dlfcn.h>
#include <filesystem>
#include <unistd.h>

#include "errors.hpp"
#include "image_files.hpp"
#include "imageio_module.hpp"

namespace pwsim {

namespace {

// The float image's channel names: Y, a grey image's luminance in OpenEXR
// (pwsim's C, premultiplied), and A; files written before issue 15 name
// the intensity C.
constexpr const char* intensity_channel = "Y";
constexpr const char* alpha_channel = "A";
constexpr const char* old_intensity_channel = "C";

// The intensity and alpha channels of a file, by name: Y (or an older
// file's C) and A. A file without those names (a foreign .tif, say):
// the first channel, and the second as alpha. -1: no alpha channel.
std::pair<int, int> float_channels(const std::vector<std::string>& names) {
  const auto index = [&](const char* n) {
    for (size_t i = 0; i < names.size(); ++i)
      if (names[i] == n)
        return static_cast<int>(i);
    return -1;
  };
  const int nchannels = static_cast<int>(names.size());
  int c = index(intensity_channel);
  if (c < 0)
    c = index(old_intensity_channel);
  int a = index(alpha_channel);
  if (c < 0)
    c = a == 0 && nchannels > 1 ? 1 : 0;
  if (a < 0 && nchannels > 1)
    a = c == 0 ? 1 : 0;
  return {c, a};
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The image module (imageio_module.hpp), loaded on first use: from
// $PWSIM_IMAGEIO_MODULE, else the build's own, else next to the running
// program. Loaded once per process and never changed after.
const ImageIoModule* load_module() {
  std::vector<std::string> tried;
  if (const char* env = std::getenv("PWSIM_IMAGEIO_MODULE"))
    tried.push_back(env);
  tried.push_back(PWSIM_IMAGEIO_MODULE_PATH);
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec)
    tried.push_back((exe.parent_path() / std::filesystem::path(PWSIM_IMAGEIO_MODULE_PATH).filename()).string());
  std::string why;
  for (const auto& path : tried) {
    if (void* h = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL)) {
      using Entry = const ImageIoModule* (*)();
      if (auto entry = reinterpret_cast<Entry>(dlsym(h, "pwsim_imageio_module_v1")))
        return entry();
      why += path + ": no pwsim_imageio_module_v1; ";
    } else {
      why += std::string(dlerror()) + "; ";
    }
  }
  throw std::runtime_error("cannot load the image module (OpenImageIO): " + why);
}

const char* const float_channel_names[2] = {intensity_channel, alpha_channel};

} // namespace

uint8_t to_8bit(float c) {
  const float v = std::fmin(1.0f, std::fmax(0.0f, c));
  return static_cast<uint8_t>(std::lround(255.0f * v));
}

const ImageIoModule& image_files() {
  static const ImageIoModule* const module = load_module();
  return *module;
}

void check_image_name(const std::string& path) {
  if (!ends_with(path, ".png") && !ends_with(path, ".exr") && !ends_with(path, ".tif") && !ends_with(path, ".tiff"))
    throw InputError(path + ": image name must end in .png, .exr, .tif or .tiff");
}

void write_image(const Image& img, const std::string& path) {
  check_image_name(path);
  const bool is_float = ends_with(path, ".exr") || ends_with(path, ".tif") || ends_with(path, ".tiff");
  const bool is_png = ends_with(path, ".png");
  const int w = static_cast<int>(img.width()), h = static_cast<int>(img.height());
  const std::string tmp = path + ".tmp" + (is_png ? ".png" : is_float && ends_with(path, ".exr") ? ".exr" : ".tif");
  std::string err;
  if (is_png) {
    std::vector<uint8_t> px(uint64_t(w) * h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        px[uint64_t(y) * w + x] = to_8bit(img.c(x, y));
    err = image_files().write_u8(tmp, w, h, 1, px.data());
  } else {
    std::vector<float> px(uint64_t(w) * h * 2);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        px[(uint64_t(y) * w + x) * 2] = img.c(x, y);
        px[(uint64_t(y) * w + x) * 2 + 1] = img.a(x, y);
      }
    err = image_files().write_f32_pair(tmp, w, h, px.data(), float_channel_names);
  }
  if (!err.empty() || std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw InputError("cannot write image '" + path + "': " + (err.empty() ? std::string("rename failed") : err));
  }
}

Image read_float_image(const std::string& path) {
  int w = 0, h = 0;
  std::vector<std::string> names;
  std::vector<float> px;
  const std::string err = image_files().read_f32(path, &w, &h, &names, &px);
  if (!err.empty())
    throw InputError("cannot read image '" + path + "': " + err);
  // Channels by name: OpenEXR keeps them sorted by name (A before Y).
  const auto [ci, ai] = float_channels(names);
  const uint64_t n = names.size();
  Image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const uint64_t i = (uint64_t(y) * w + x) * n;
      img.set(x, y, px[i + ci], ai >= 0 ? px[i + ai] : 0.0f);
    }
  return img;
}

namespace {

// Largest and root-mean-square |a - b| over the C values, each mapped by f.
template <class F> std::pair<double, double> c_errors(const Image& a, const Image& b, F f) {
  double worst = 0, sum = 0;
  for (uint32_t y = 0; y < a.height(); ++y)
    for (uint32_t x = 0; x < a.width(); ++x) {
      const double d = std::fabs(double(f(a.c(x, y))) - double(f(b.c(x, y))));
      worst = std::max(worst, d);
      sum += d * d;
    }
  const double n = double(a.width()) * a.height();
  return {worst, n > 0 ? std::sqrt(sum / n) : 0.0};
}

} // namespace

ImageComparison compare_images(const Image& a, const Image& b) {
  ImageComparison r;
  if (a.width() != b.width() || a.height() != b.height())
    throw std::invalid_argument("compare_images: sizes differ");
  std::tie(r.max_abs_diff_float, r.rmse_float) = c_errors(a, b, [](float c) { return c; });
  const double rmse8 = c_errors(a, b, [](float c) { return float(to_8bit(c)); }).second;
  r.rmse_8bit = rmse8;
  // PSNR of 8-bit images, peak 255.
  r.psnr_8bit_db = rmse8 > 0 ? 20.0 * std::log10(255.0 / rmse8) : std::numeric_limits<double>::infinity();
  return r;
}

std::string image_digest(const Image& img) {
  uint64_t h = 1469598103934665603ull;
  const auto eat = [&h](const void* p, size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) {
      h ^= b[i];
      h *= 1099511628211ull;
    }
  };
  const uint32_t wh[2] = {img.width(), img.height()};
  eat(wh, sizeof wh);
  eat(img.c_plane().data(), img.c_plane().size() * sizeof(float));
  eat(img.a_plane().data(), img.a_plane().size() * sizeof(float));
  char out[17];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
  return out;
}

} // namespace pwsim
