// Scenes and volumes: what loads, and bad input named by file and line.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>

#include <gtest/gtest.h>
#include <nifti1_io.h>
#include <teem/nrrd.h>

#include "errors.hpp"
#include "harness.hpp"
#include "scene.hpp"
#include "volume_io.hpp"

using namespace pwsim;

namespace {

std::string write_scene(const std::string& text) {
  const std::string path = test::temp_dir("scene") + "/scene.toml";
  test::write_text(path, text);
  return path;
}

std::string scene_error(const std::string& text) {
  try {
    load_scene(write_scene(text));
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string volume_error(const std::string& path, const RawFormat& f = {}) {
  try {
    load_volume_file(path, f);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

} // namespace

TEST(Scene, FullSceneLoads) {
  const auto path = write_scene(R"([volume]
source = "box64"
threshold = 10

[classification]
opacity = [[0, 0.0], [255, 0.2]]
intensity = [[0, 0.0], [128, 0.5], [255, 1.0]]

[view]
rotation_deg = [30.0, 20.0, 0.0]

[render]
filter = "nearest"

[shading]
ambient = 0.3
lights = [{direction = [0, 0, -1]}, {direction = [1, 1, 0], intensity = 0.5}]
)");
  const Scene s = load_scene(path);
  EXPECT_EQ(s.volume_source, "box64");
  EXPECT_EQ(s.threshold, 10);
  EXPECT_EQ(s.render.filter, Filter::nearest);
  EXPECT_EQ(s.view_deg[0], 30.0);
  ASSERT_TRUE(s.shading.has_value());
  EXPECT_EQ(s.shading->lights.size(), 2u);
  EXPECT_DOUBLE_EQ(s.intensity(64), 0.25);
  EXPECT_DOUBLE_EQ(s.opacity(1000), 0.2); // clamped to the end point
}

TEST(Scene, RelativePathIsRelativeToTheSceneFolder) {
  const auto path = write_scene("[volume]\nsource = \"head.raw\"\ndims = [2, 2, 2]\ntype = \"uint8\"\n");
  const Scene s = load_scene(path);
  EXPECT_EQ(s.volume_source, (std::filesystem::path(path).parent_path() / "head.raw").string());
}

TEST(Scene, MisspeltKeyNamesFileAndLine) {
  const auto err = scene_error("[volume]\nsource = \"box64\"\n\n[view]\nrotaton_deg = [1, 2, 3]\n");
  EXPECT_TRUE(std::regex_search(err, std::regex("scene\\.toml:5: unknown key 'rotaton_deg' in \\[view\\]"))) << err;
}

TEST(Scene, ValuesOutOfRange) {
  EXPECT_NE(scene_error("[volume]\nsource = \"box64\"\n[classification]\nopacity = [[0, 0.0], [255, 1.5]]\n")
                .find(":4: opacity output 1.5 is outside [0, 1]"),
            std::string::npos);
  EXPECT_NE(scene_error("[volume]\nsource = \"box64\"\n[view]\nrotation_deg = [1, 2]\n").find("three numbers"),
            std::string::npos);
  EXPECT_NE(scene_error("[volume]\nsource = \"box64\"\n[render]\nfilter = \"cubic\"\n").find("cubic"),
            std::string::npos);
  EXPECT_NE(scene_error("[volume]\nsource = \"box64\"\n[view]\nrotation_deg = [nan, 0, 0]\n").find("finite"),
            std::string::npos);
  EXPECT_NE(scene_error("[volume]\nsource = \"x.raw\"\ndims = [0, 2, 2]\n").find("dims"), std::string::npos);
  EXPECT_NE(scene_error("[view]\n").find("no [volume]"), std::string::npos);
  // Negative shading weights and light intensities (they were taken).
  EXPECT_NE(scene_error("[volume]\nsource = \"box64\"\n[shading]\nambient = -5\n").find("scene.toml:4: ambient must be >= 0"),
            std::string::npos);
  EXPECT_NE(scene_error("[volume]\nsource = \"box64\"\n[shading]\ndiffuse = -1\n").find("diffuse must be >= 0"),
            std::string::npos);
  EXPECT_NE(scene_error("[volume]\nsource = \"box64\"\n[shading]\nlights = [{direction = [0, 0, 1], intensity = -3}]\n")
                .find("a light's intensity must be >= 0"),
            std::string::npos);
  EXPECT_NE(scene_error("[volume\nsource=1").find("scene.toml:1:"), std::string::npos);
}

TEST(Scene, ViewMustBeThreeNumbers) {
  EXPECT_EQ(parse_view("30,20,0", "--view")[0], 30.0);
  EXPECT_EQ(parse_view("-1.5, 2e1, 0", "--view")[1], 20.0);
  for (const char* bad : {"30,20", "30,20,0,1", "a,b,c", "30,,0", "inf,0,0", "1,2,3x"})
    EXPECT_THROW(parse_view(bad, "--view"), InputError) << bad;
}

TEST(Volume, BuiltinsHaveTheirDocumentedShapes) {
  const Volume box = make_box(64);
  uint64_t full = 0;
  for (float v : box.v)
    full += v > 0;
  EXPECT_EQ(full, 29791u); // 31^3, the paper's node count without condensation
  EXPECT_EQ(box.at(16, 16, 16), 255.0f);
  EXPECT_EQ(box.at(15, 16, 16), 0.0f);
  EXPECT_EQ(box.at(46, 46, 46), 255.0f);
  const Volume ml = make_marschner_lobb(64);
  const auto [lo, hi] = std::minmax_element(ml.v.begin(), ml.v.end());
  EXPECT_GE(*lo, 0.0f);
  EXPECT_LE(*hi, 255.0f);
}

TEST(Volume, BrainFromTheRealHeads) {
  const Volume b = make_builtin_volume("brain64");
  EXPECT_EQ(b.dims, (Dims{64, 64, 64}));
  double sum = 0;
  for (float v : b.v)
    sum += v;
  EXPECT_GT(sum / b.size(), 5.0); // a head, not an empty box
  const Volume s = make_builtin_volume("brainsmall64");
  EXPECT_EQ(s.dims, (Dims{64, 64, 64}));
}

TEST(Volume, DownsamplingAveragesExactly) {
  Volume v;
  v.dims = {4, 4, 4};
  v.v.assign(64, 0.0f);
  for (uint32_t i = 0; i < 64; ++i)
    v.v[i] = static_cast<float>(i);
  const Volume d = downsample_to_cube(v, 2);
  // Output voxel (0,0,0) averages x,y,z in {0,1}: (0+1+4+5+16+17+20+21)/8.
  EXPECT_FLOAT_EQ(d.at(0, 0, 0), 10.5f);
}

TEST(Volume, RawRoundTripAndBadSizes) {
  const std::string dir = test::temp_dir("raw");
  std::vector<uint16_t> data(2 * 3 * 4);
  for (size_t i = 0; i < data.size(); ++i)
    data[i] = static_cast<uint16_t>(i * 100);
  {
    std::ofstream(dir + "/v.raw", std::ios::binary)
        .write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size() * 2));
  }
  const Volume v = load_volume_file(dir + "/v.raw", {{2, 3, 4}, "uint16"});
  EXPECT_EQ(v.at(1, 2, 3), 2300.0f);
  EXPECT_NE(volume_error(dir + "/v.raw", {{2, 3, 5}, "uint16"}).find("truncated"), std::string::npos);
  EXPECT_NE(volume_error(dir + "/v.raw", {{2, 3, 2}, "uint16"}).find("wrong dims"), std::string::npos);
  EXPECT_NE(volume_error(dir + "/v.raw", {{2, 3, 4}, "int7"}).find("int7"), std::string::npos);
  EXPECT_NE(volume_error(dir + "/missing.raw", {{2, 3, 4}, "uint8"}).find("missing.raw"), std::string::npos);
  EXPECT_NE(volume_error(dir + "/v.raw", {{100000, 100000, 100000}, "uint8"}).find("exceed"), std::string::npos);
}

TEST(Volume, NanInAFloatVolumeIsNamed) {
  const std::string dir = test::temp_dir("nan");
  std::vector<float> data(8, 1.0f);
  data[5] = std::nanf("");
  std::ofstream(dir + "/v.raw", std::ios::binary).write(reinterpret_cast<const char*>(data.data()), 32);
  const auto err = volume_error(dir + "/v.raw", {{2, 2, 2}, "float32"});
  EXPECT_NE(err.find("voxel (1, 0, 1) is NaN"), std::string::npos) << err;
  data[5] = INFINITY;
  std::ofstream(dir + "/w.raw", std::ios::binary).write(reinterpret_cast<const char*>(data.data()), 32);
  EXPECT_NE(volume_error(dir + "/w.raw", {{2, 2, 2}, "float32"}).find("infinite"), std::string::npos);
}

TEST(Volume, NrrdWrittenByTeemLoads) {
  const std::string path = test::temp_dir("nrrd") + "/v.nrrd";
  std::vector<uint8_t> data(3 * 4 * 5);
  for (size_t i = 0; i < data.size(); ++i)
    data[i] = static_cast<uint8_t>(i);
  Nrrd* n = nrrdNew();
  ASSERT_EQ(nrrdWrap_va(n, data.data(), nrrdTypeUChar, 3, size_t{3}, size_t{4}, size_t{5}), 0);
  ASSERT_EQ(nrrdSave(path.c_str(), n, nullptr), 0);
  nrrdNix(n);
  const Volume v = load_volume_file(path, {});
  EXPECT_EQ(v.dims, (Dims{3, 4, 5}));
  EXPECT_EQ(v.at(2, 3, 4), 59.0f);
  // Truncate it: a clear error, not a crash.
  const std::string text = test::read_text(path);
  test::write_text(path, text.substr(0, text.size() - 10));
  EXPECT_NE(volume_error(path).find("v.nrrd"), std::string::npos);
  test::write_text(path, "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 100000 100000 100000\nencoding: raw\n\n");
  EXPECT_NE(volume_error(path).find("exceed"), std::string::npos);
}

TEST(Volume, NiftiWrittenByNiftiLibLoads) {
  const std::string path = test::temp_dir("nii") + "/v.nii";
  int dims[8] = {3, 3, 4, 5, 1, 1, 1, 1};
  nifti_image* nim = nifti_make_new_nim(dims, DT_FLOAT32, 1);
  ASSERT_NE(nim, nullptr);
  auto* f = static_cast<float*>(nim->data);
  for (int i = 0; i < 60; ++i)
    f[i] = i * 0.5f;
  ASSERT_EQ(nifti_set_filenames(nim, path.c_str(), 0, 1), 0);
  nifti_image_write(nim);
  nifti_image_free(nim);
  const Volume v = load_volume_file(path, {});
  EXPECT_EQ(v.dims, (Dims{3, 4, 5}));
  EXPECT_FLOAT_EQ(v.at(2, 3, 4), 29.5f);
  const std::string text = test::read_text(path);
  test::write_text(path, text.substr(0, 400));
  EXPECT_NE(volume_error(path).find("v.nii"), std::string::npos);
  // A dimension below 1 in the header (nifticlib reads it as 1, and a 3 x
  // -4 x 5 header loaded as 3 x 1 x 5 with the rest of the data ignored).
  std::string neg = text;
  const short minus4 = -4;
  std::memcpy(neg.data() + 44, &minus4, 2); // dim[2] of the NIfTI-1 header (int16 dim[8] at byte 40)
  test::write_text(path, neg);
  EXPECT_NE(volume_error(path).find("v.nii: NIfTI header dims 3 x -4 x 5: each must be at least 1"), std::string::npos)
      << volume_error(path);
}

TEST(Volume, DenHeaderIsChecked) {
  const std::string path = test::temp_dir("den") + "/v.den";
  test::write_text(path, std::string("\x02\x00", 2) + std::string(60, '\0'));
  EXPECT_NE(volume_error(path).find("not a .den file"), std::string::npos);
  test::write_text(path, std::string("\x01\x00", 2));
  EXPECT_NE(volume_error(path).find("truncated"), std::string::npos);
}
