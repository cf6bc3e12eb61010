// The image module (algorithms/imageio/imageio_module.hpp), loaded on first
// use by core/image.cpp. Internal to the core library: image.hpp and
// figures.hpp are the interface.
#pragma once

#include "imageio_module.hpp"

namespace pwsim {

// Throws std::runtime_error naming the paths tried when the module cannot be loaded.
const ImageIoModule& image_files();

} // namespace pwsim
