// The image module on OpenImageIO (imageio_module.hpp).
#include <OpenImageIO/imageio.h>

#include "imageio_module.hpp"

namespace {

std::string write_u8(const std::string& path, int w, int h, int channels, const uint8_t* px) {
  auto out = OIIO::ImageOutput::create(path);
  if (!out)
    return OIIO::geterror();
  const OIIO::ImageSpec spec(w, h, channels, OIIO::TypeDesc::UINT8);
  const bool ok = out->open(path, spec) && out->write_image(OIIO::TypeDesc::UINT8, px);
  return out->close() && ok ? std::string() : out->geterror();
}

std::string write_f32_pair(const std::string& path, int w, int h, const float* px, const char* const names[2]) {
  auto out = OIIO::ImageOutput::create(path);
  if (!out)
    return OIIO::geterror();
  OIIO::ImageSpec spec(w, h, 2, OIIO::TypeDesc::FLOAT);
  spec.channelnames = {names[0], names[1]};
  spec.alpha_channel = 1; // the first channel is premultiplied by the second (associated alpha)
  // OpenEXR files get a capture date unless one is given; a fixed one
  // keeps the same inputs giving the same bytes.
  spec.attribute("DateTime", "1970:01:01 00:00:00");
  const bool ok = out->open(path, spec) && out->write_image(OIIO::TypeDesc::FLOAT, px);
  return out->close() && ok ? std::string() : out->geterror();
}

std::string read_f32(const std::string& path, int* w, int* h, std::vector<std::string>* names,
                     std::vector<float>* px) {
  auto in = OIIO::ImageInput::open(path);
  if (!in)
    return OIIO::geterror();
  const auto& spec = in->spec();
  *w = spec.width;
  *h = spec.height;
  names->assign(spec.channelnames.begin(), spec.channelnames.end());
  px->resize(uint64_t(spec.width) * spec.height * spec.nchannels);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px->data()))
    return in->geterror();
  return {};
}

constexpr pwsim::ImageIoModule module{write_u8, write_f32_pair, read_f32};

} // namespace

extern "C" const pwsim::ImageIoModule* pwsim_imageio_module_v1() { return &module; }
