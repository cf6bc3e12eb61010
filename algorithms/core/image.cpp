#include "image.hpp"

#include <cmath>
#include <cstdio>
#include <utility>
#include <limits>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include "errors.hpp"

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
std::pair<int, int> float_channels(const OIIO::ImageSpec& spec) {
  int c = spec.channelindex(intensity_channel);
  if (c < 0)
    c = spec.channelindex(old_intensity_channel);
  int a = spec.channelindex(alpha_channel);
  if (c < 0)
    c = a == 0 && spec.nchannels > 1 ? 1 : 0;
  if (a < 0 && spec.nchannels > 1)
    a = c == 0 ? 1 : 0;
  return {c, a};
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

OIIO::ImageBuf c_buffer(const Image& img, bool eight_bit) {
  OIIO::ImageSpec spec(static_cast<int>(img.width()), static_cast<int>(img.height()), 1, OIIO::TypeDesc::FLOAT);
  OIIO::ImageBuf buf(spec);
  for (uint32_t y = 0; y < img.height(); ++y)
    for (uint32_t x = 0; x < img.width(); ++x) {
      const float v = eight_bit ? static_cast<float>(to_8bit(img.c(x, y))) : img.c(x, y);
      buf.setpixel(static_cast<int>(x), static_cast<int>(y), &v, 1);
    }
  return buf;
}

} // namespace

uint8_t to_8bit(float c) {
  const float v = std::fmin(1.0f, std::fmax(0.0f, c));
  return static_cast<uint8_t>(std::lround(255.0f * v));
}

void write_image(const Image& img, const std::string& path) {
  const bool is_float = ends_with(path, ".exr") || ends_with(path, ".tif") || ends_with(path, ".tiff");
  const bool is_png = ends_with(path, ".png");
  if (!is_float && !is_png)
    throw InputError(path + ": image name must end in .png, .exr, .tif or .tiff");
  const int w = static_cast<int>(img.width()), h = static_cast<int>(img.height());
  const std::string tmp = path + ".tmp" + (is_png ? ".png" : is_float && ends_with(path, ".exr") ? ".exr" : ".tif");
  auto out = OIIO::ImageOutput::create(tmp);
  if (!out)
    throw InputError("cannot write image '" + path + "': " + OIIO::geterror());
  bool ok;
  if (is_png) {
    OIIO::ImageSpec spec(w, h, 1, OIIO::TypeDesc::UINT8);
    std::vector<uint8_t> px(uint64_t(w) * h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        px[uint64_t(y) * w + x] = to_8bit(img.c(x, y));
    ok = out->open(tmp, spec) && out->write_image(OIIO::TypeDesc::UINT8, px.data());
  } else {
    OIIO::ImageSpec spec(w, h, 2, OIIO::TypeDesc::FLOAT);
    spec.channelnames = {intensity_channel, alpha_channel};
    spec.alpha_channel = 1; // C is premultiplied by A (associated alpha), as OpenEXR's Y and A are
    // OpenEXR files get a capture date unless one is given; a fixed one
    // keeps the same inputs giving the same bytes.
    spec.attribute("DateTime", "1970:01:01 00:00:00");
    std::vector<float> px(uint64_t(w) * h * 2);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        px[(uint64_t(y) * w + x) * 2] = img.c(x, y);
        px[(uint64_t(y) * w + x) * 2 + 1] = img.a(x, y);
      }
    ok = out->open(tmp, spec) && out->write_image(OIIO::TypeDesc::FLOAT, px.data());
  }
  ok = out->close() && ok;
  if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw InputError("cannot write image '" + path + "': " + out->geterror());
  }
}

Image read_float_image(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  if (!in)
    throw InputError("cannot read image '" + path + "': " + OIIO::geterror());
  const auto& spec = in->spec();
  std::vector<float> px(uint64_t(spec.width) * spec.height * spec.nchannels);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data()))
    throw InputError("cannot read image '" + path + "': " + in->geterror());
  // Channels by name: OpenEXR keeps them sorted by name (A before Y).
  const auto [ci, ai] = float_channels(spec);
  Image img(spec.width, spec.height);
  for (int y = 0; y < spec.height; ++y)
    for (int x = 0; x < spec.width; ++x) {
      const uint64_t i = (uint64_t(y) * spec.width + x) * spec.nchannels;
      img.set(x, y, px[i + ci], ai >= 0 ? px[i + ai] : 0.0f);
    }
  return img;
}

ImageComparison compare_images(const Image& a, const Image& b) {
  ImageComparison r;
  if (a.width() != b.width() || a.height() != b.height())
    throw std::invalid_argument("compare_images: sizes differ");
  const auto fa = c_buffer(a, false), fb = c_buffer(b, false);
  const auto cf = OIIO::ImageBufAlgo::compare(fa, fb, 0.0f, 0.0f);
  r.max_abs_diff_float = cf.maxerror;
  r.rmse_float = cf.rms_error;
  const auto ea = c_buffer(a, true), eb = c_buffer(b, true);
  const auto ce = OIIO::ImageBufAlgo::compare(ea, eb, 0.0f, 0.0f);
  r.rmse_8bit = ce.rms_error;
  // PSNR of 8-bit images, peak 255.
  r.psnr_8bit_db = ce.rms_error > 0 ? 20.0 * std::log10(255.0 / ce.rms_error) : std::numeric_limits<double>::infinity();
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
