// The image files' reading and writing, as a module pwsim loads only when
// it reads or writes an image (core/image.cpp): OpenImageIO brings about
// 260 shared libraries, which a run that writes no image should not load.
// Both sides are built together (same compiler and library), so the
// interface is plain C++; errors come back as text, not exceptions.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace pwsim {

struct ImageIoModule {
  // Writes w x h pixels of `channels` 8-bit channels, interleaved; the
  // format from the file name. Returns "" or the error.
  std::string (*write_u8)(const std::string& path, int w, int h, int channels, const uint8_t* px);
  // Writes w x h pixels of two float32 channels, interleaved, named
  // `names` (the second is alpha, associated), with a fixed date so that
  // the same pixels give the same bytes. Returns "" or the error.
  std::string (*write_f32_pair)(const std::string& path, int w, int h, const float* px, const char* const names[2]);
  // Reads every channel as float32, interleaved, with their names.
  std::string (*read_f32)(const std::string& path, int* w, int* h, std::vector<std::string>* names,
                          std::vector<float>* px);
};

} // namespace pwsim

// The module's one entry point (dlsym name "pwsim_imageio_module_v1").
extern "C" const pwsim::ImageIoModule* pwsim_imageio_module_v1();
