// libFuzzer target for the volume, scene and platform loaders. The first
// byte picks the loader, the rest is the file. A loader may refuse an input
// only with InputError (exit status 2 in pwsim); anything else (another
// exception, a crash, a sanitizer report, a hang) is a bug.
// Build and run: tools/fuzz.sh (clang, -fsanitize=fuzzer,address,undefined).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>

#include <unistd.h>

#include "errors.hpp"
#include "platform_spec.hpp"
#include "scene.hpp"
#include "volume_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1)
    return 0;
  static const char* const ext[] = {".toml", ".xml", ".nrrd", ".nii", ".den", ".raw"};
  const unsigned kind = data[0] % 6;
  const std::string path = "/tmp/pwsim-fuzz-" + std::to_string(getpid()) + ext[kind];
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
  }
  try {
    switch (kind) {
    case 0: pwsim::load_scene(path); break;
    case 1: pwsim::PlatformSpec::load(path); break;
    case 5: pwsim::load_volume_file(path, {{8, 8, 8}, "uint8"}); break;
    default: pwsim::load_volume_file(path, {}); break;
    }
  } catch (const pwsim::InputError&) {
  }
  std::remove(path.c_str());
  return 0;
}
