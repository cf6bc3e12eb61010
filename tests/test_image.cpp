// Float images read back by channel name (core/image.hpp).
#include <algorithm>
#include <filesystem>
#include <string>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include "image.hpp"

using namespace pwsim;

namespace {

std::string temp_file(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("pwsim-test-image-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

Image test_image() {
  Image img(3, 2);
  for (uint32_t y = 0; y < 2; ++y)
    for (uint32_t x = 0; x < 3; ++x)
      img.set(x, y, 0.1f * float(x + 3 * y) + 0.05f, 0.9f - 0.1f * float(x));
  return img;
}

// Writes `img` with OpenImageIO directly, channels named `names` (C first).
void write_raw(const Image& img, const std::string& path, std::vector<std::string> names) {
  OIIO::ImageSpec spec(3, 2, 2, OIIO::TypeDesc::FLOAT);
  spec.channelnames = std::move(names);
  std::vector<float> px;
  for (uint32_t y = 0; y < 2; ++y)
    for (uint32_t x = 0; x < 3; ++x)
      px.insert(px.end(), {img.c(x, y), img.a(x, y)});
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out && out->open(path, spec) && out->write_image(OIIO::TypeDesc::FLOAT, px.data()) && out->close());
}

void expect_same(const Image& back, const Image& img, const std::string& what) {
  ASSERT_EQ(back.width(), img.width()) << what;
  ASSERT_EQ(back.height(), img.height()) << what;
  for (uint32_t y = 0; y < img.height(); ++y)
    for (uint32_t x = 0; x < img.width(); ++x) {
      EXPECT_EQ(back.c(x, y), img.c(x, y)) << what << " " << x << "," << y;
      EXPECT_EQ(back.a(x, y), img.a(x, y)) << what << " " << x << "," << y;
    }
}

} // namespace

// The .exr names its channels as OpenEXR names a grey image with
// premultiplied alpha: Y (pwsim's C) and A. (The file stores them sorted,
// A first; OpenImageIO presents the standard names Y, A in that order.)
TEST(FloatImage, ExrChannelsAreYAndA) {
  const Image img = test_image();
  const std::string path = temp_file("ya.exr");
  write_image(img, path);
  auto in = OIIO::ImageInput::open(path);
  ASSERT_TRUE(in);
  const OIIO::ImageSpec& spec = in->spec();
  ASSERT_EQ(spec.nchannels, 2);
  std::vector<std::string> names = spec.channelnames;
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"A", "Y"}));
  EXPECT_EQ(spec.alpha_channel, spec.channelindex("A"));
  std::vector<float> px(3 * 2 * 2);
  ASSERT_TRUE(in->read_image(0, 0, 0, 2, OIIO::TypeDesc::FLOAT, px.data()));
  EXPECT_EQ(px[2 * 4 + spec.channelindex("Y")], img.c(1, 1));
  EXPECT_EQ(px[2 * 4 + spec.channelindex("A")], img.a(1, 1));
}

// Files of pwsim before issue 15 name the intensity C; files without the
// names give C first.
TEST(FloatImage, OlderAndUnnamedChannelsStillRead) {
  const Image img = test_image();
  write_raw(img, temp_file("ca.exr"), {"C", "A"});
  expect_same(read_float_image(temp_file("ca.exr")), img, "C, A exr");
  write_raw(img, temp_file("plain.tif"), {"R", "G"});
  expect_same(read_float_image(temp_file("plain.tif")), img, "unnamed tif");
}

// OpenEXR sorts channels by name, so the file holds A before C; a reader
// by position would swap them. Values chosen so that a swap is visible.
// Float channels round-trip exactly (no conversion on the way).
TEST(FloatImage, ExrAndTiffReadBackByChannelName) {
  const Image img = test_image();
  for (const char* ext : {".exr", ".tif"}) {
    const std::string path = temp_file(std::string("ya") + ext);
    write_image(img, path);
    expect_same(read_float_image(path), img, ext);
  }
}
