// Images (docs/conventions.md): pixel (x, y) = screen-space column (x, y), row 0
// at the top of the file. Channel C (composited intensity) and A (opacity).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace pwsim {

class Image {
public:
  Image() = default;
  Image(uint32_t w, uint32_t h) : w_(w), h_(h), c_(uint64_t{w} * h, 0.0f), a_(uint64_t{w} * h, 0.0f) {}
  uint32_t width() const { return w_; }
  uint32_t height() const { return h_; }
  float c(uint32_t x, uint32_t y) const { return c_[uint64_t{y} * w_ + x]; }
  float a(uint32_t x, uint32_t y) const { return a_[uint64_t{y} * w_ + x]; }
  void set(uint32_t x, uint32_t y, float c, float a) {
    c_[uint64_t{y} * w_ + x] = c;
    a_[uint64_t{y} * w_ + x] = a;
  }
  const std::vector<float>& c_plane() const { return c_; }
  const std::vector<float>& a_plane() const { return a_; }

private:
  uint32_t w_ = 0, h_ = 0;
  std::vector<float> c_, a_;
};

// 8-bit value of a pixel: round(255 * clamp(C, 0, 1)).
uint8_t to_8bit(float c);

// PNG (8-bit grey of C) or, by extension, .exr / .tif / .tiff (float,
// C in a channel named "Y" and A in "A", the names OpenEXR gives a grey
// image with premultiplied alpha). OpenEXR keeps the channels sorted by
// name, so an .exr holds A first: read it by channel name
// (docs/conventions.md). InputError if it cannot be written.
void write_image(const Image& img, const std::string& path);
// InputError unless `path` names a kind write_image writes (.png, .exr,
// .tif, .tiff): checked before a run as well as at the write.
void check_image_name(const std::string& path);
// Reads a float image by channel name: C from "Y" (or "C", the name before
// issue 15), A from "A"; a file without those names: the first channel as
// C and the second as A.
Image read_float_image(const std::string& path);

struct ImageComparison {
  double max_abs_diff_float = 0; // over C
  double rmse_8bit = 0;          // of the 8-bit C values (to_8bit), in 0..255 units
  double psnr_8bit_db = 0;       // infinity when identical
  double rmse_float = 0;
};
// Compares the C channels: the largest and RMS difference of the float
// values and the RMS difference of their 8-bit values, over all pixels
// (what OpenImageIO's ImageBufAlgo::compare gives; computed here, so that a
// run writing no image does not load OpenImageIO).
ImageComparison compare_images(const Image& a, const Image& b);
// A 64-bit FNV-1a digest of the float image (width, height, then every C
// and every A value's bytes, row by row), as 16 hex digits: two images
// have the same digest when they are equal bit for bit (barring a
// collision), so reports say whether two runs drew the same image.
std::string image_digest(const Image& img);

} // namespace pwsim
