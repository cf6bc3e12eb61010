// Float images read back by channel name (core/image.hpp).
#include <filesystem>
#include <string>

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

} // namespace

// OpenEXR sorts channels by name, so the file holds A before C; a reader
// by position would swap them. Values chosen so that a swap is visible.
TEST(FloatImage, ExrAndTiffReadBackByChannelName) {
  Image img(3, 2);
  for (uint32_t y = 0; y < 2; ++y)
    for (uint32_t x = 0; x < 3; ++x)
      img.set(x, y, 0.1f * float(x + 3 * y) + 0.05f, 0.9f - 0.1f * float(x));
  for (const char* ext : {".exr", ".tif"}) {
    const std::string path = temp_file(std::string("ca") + ext);
    write_image(img, path);
    const Image back = read_float_image(path);
    ASSERT_EQ(back.width(), 3u);
    ASSERT_EQ(back.height(), 2u);
    for (uint32_t y = 0; y < 2; ++y)
      for (uint32_t x = 0; x < 3; ++x) {
        // Float channels round-trip exactly (no conversion on the way).
        EXPECT_EQ(back.c(x, y), img.c(x, y)) << ext << " " << x << "," << y;
        EXPECT_EQ(back.a(x, y), img.a(x, y)) << ext << " " << x << "," << y;
      }
  }
}
