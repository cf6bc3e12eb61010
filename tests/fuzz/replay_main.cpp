// The fuzz target (fuzz_loaders.cpp) in ctest, without libFuzzer: a
// driver that (1) loads one valid input of each kind (a scene, a raw, a
// NRRD and a NIfTI volume, a platform file) with its loader and requires
// it to load, (2) runs the target on those seeds and on the malformed
// corpus, then (3) on random mutations of them (byte flips, random bytes,
// truncations, repeated slices, interesting integers; SplitMix64 with a
// printed seed) for a few seconds. A loader may refuse a mutant only with
// InputError (the target swallows it); any other exception or a crash
// fails the test. Coverage-guided fuzzing with sanitizers: tools/fuzz.sh.
//
//   fuzz_replay CORPUS_DIR PLATFORM_XML [SECONDS] [SEED]
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "patterns.hpp"
#include "platform_spec.hpp"
#include "scene.hpp"
#include "volume_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace {

using Bytes = std::vector<uint8_t>;

Bytes read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string s = ss.str();
  return Bytes(s.begin(), s.end());
}

void write_file(const std::string& path, const Bytes& b) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

Bytes text(const std::string& s) { return Bytes(s.begin(), s.end()); }

// An 8^3 uint8 volume, values 0..255 in a ramp.
Bytes voxels() {
  Bytes v(512);
  for (size_t i = 0; i < v.size(); ++i)
    v[i] = static_cast<uint8_t>(i * 7);
  return v;
}

Bytes nrrd() {
  Bytes b = text("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 8 8 8\nencoding: raw\n\n");
  const Bytes v = voxels();
  b.insert(b.end(), v.begin(), v.end());
  return b;
}

// NIfTI-1 single file: 348-byte header, 4-byte extension flag, data at 352.
Bytes nifti() {
  Bytes h(352, 0);
  const auto put32 = [&](size_t off, int32_t x) { std::memcpy(h.data() + off, &x, 4); };
  const auto put16 = [&](size_t off, int16_t x) { std::memcpy(h.data() + off, &x, 2); };
  const auto putf = [&](size_t off, float x) { std::memcpy(h.data() + off, &x, 4); };
  put32(0, 348);
  const int16_t dim[8] = {3, 8, 8, 8, 1, 1, 1, 1};
  for (int i = 0; i < 8; ++i)
    put16(40 + 2 * static_cast<size_t>(i), dim[i]);
  put16(70, 2); // DT_UNSIGNED_CHAR
  put16(72, 8); // bitpix
  for (int i = 0; i < 8; ++i)
    putf(76 + 4 * static_cast<size_t>(i), 1.0f);
  putf(108, 352.0f); // vox_offset
  putf(112, 1.0f);   // scl_slope
  std::memcpy(h.data() + 344, "n+1\0", 4);
  const Bytes v = voxels();
  h.insert(h.end(), v.begin(), v.end());
  return h;
}

struct Seed {
  uint8_t kind; // the target's selector: 0 scene, 1 platform, 2 NRRD, 3 NIfTI, 4 .den, 5 raw (8^3 uint8)
  std::string name;
  Bytes data;
};

const char* const ext[] = {".toml", ".xml", ".nrrd", ".nii", ".den", ".raw"};

// Loads a valid seed with its own loader; throws what the loader throws.
void load_valid(const Seed& s, const std::string& dir) {
  const std::string path = dir + "/valid" + ext[s.kind];
  write_file(path, s.data);
  switch (s.kind) {
  case 0: (void)pwsim::load_scene(path); break;
  case 1: (void)pwsim::PlatformSpec::load(path); break;
  case 5: {
    const pwsim::Volume v = pwsim::load_volume_file(path, {{8, 8, 8}, "uint8"});
    if (v.dims != pwsim::Dims{8, 8, 8})
      throw std::runtime_error("raw seed: wrong dims");
    break;
  }
  default: {
    const pwsim::Volume v = pwsim::load_volume_file(path, {});
    if (v.dims != pwsim::Dims{8, 8, 8})
      throw std::runtime_error(s.name + ": wrong dims");
  }
  }
}

void run(uint8_t kind, const Bytes& data) {
  Bytes in;
  in.reserve(data.size() + 1);
  in.push_back(kind);
  in.insert(in.end(), data.begin(), data.end());
  LLVMFuzzerTestOneInput(in.data(), in.size());
}

Bytes mutate(Bytes b, pwsim::SplitMix64& rng) {
  static const uint32_t interesting[] = {0, 1, 2, 7, 8, 255, 256, 348, 352, 65535, 65536, 0x7fffffff, 0x80000000,
                                         0xffffffff};
  const uint64_t n = 1 + rng.below(4);
  for (uint64_t k = 0; k < n; ++k) {
    const uint64_t op = rng.below(6);
    if (b.empty() && op != 4)
      continue;
    const size_t at = b.empty() ? 0 : static_cast<size_t>(rng.below(b.size()));
    switch (op) {
    case 0: b[at] ^= static_cast<uint8_t>(1u << rng.below(8)); break;
    case 1: b[at] = static_cast<uint8_t>(rng.below(256)); break;
    case 2: b.resize(at); break; // truncate
    case 3: {                    // repeat a slice
      const size_t len = static_cast<size_t>(rng.below(std::min<size_t>(64, b.size() - at) + 1));
      const Bytes slice(b.begin() + static_cast<long>(at), b.begin() + static_cast<long>(at + len));
      b.insert(b.begin() + static_cast<long>(at), slice.begin(), slice.end());
      break;
    }
    case 4: b.insert(b.begin() + static_cast<long>(at), static_cast<uint8_t>(rng.below(256))); break;
    default: {
      const uint32_t x = interesting[rng.below(sizeof interesting / sizeof interesting[0])];
      const size_t w = std::min<size_t>(4, b.size() - at);
      std::memcpy(b.data() + at, &x, w);
    }
    }
  }
  return b;
}

} // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: fuzz_replay CORPUS_DIR PLATFORM_XML [SECONDS] [SEED]\n");
    return 2;
  }
  const std::string corpus = argv[1], platform = argv[2];
  const double seconds = argc > 3 ? std::stod(argv[3]) : 3.0;
  const uint64_t seed = argc > 4 ? std::stoull(argv[4]) : 1;
  const std::string dir = (std::filesystem::temp_directory_path() / ("pwsim-fuzz-replay-" + std::to_string(seed))).string();
  std::filesystem::create_directories(dir);

  std::vector<Seed> seeds{
      {0, "scene", text("[volume]\nsource = \"box64\"\nthreshold = 10\n[view]\nrotation_deg = [30.0, 20.0, 0.0]\n"
                         "[classification]\nopacity = [[0, 0.0], [255, 0.5]]\n[render]\nfilter = \"trilinear\"\n")},
      {1, "platform", read_file(platform)},
      {2, "nrrd", nrrd()},
      {3, "nifti", nifti()},
      {5, "raw", voxels()},
  };
  // (1) The valid seeds load.
  for (const Seed& s : seeds) {
    try {
      load_valid(s, dir);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "fuzz_replay: the valid %s seed does not load: %s\n", s.name.c_str(), e.what());
      return 1;
    }
  }
  const size_t valid = seeds.size();
  // (2) The malformed corpus, by extension.
  for (const auto& e : std::filesystem::directory_iterator(corpus)) {
    const std::string x = e.path().extension().string();
    for (uint8_t k = 0; k < 6; ++k)
      if (x == ext[k])
        seeds.push_back({k, e.path().filename().string(), read_file(e.path().string())});
  }
  uint64_t inputs = 0;
  try {
    for (const Seed& s : seeds) {
      run(s.kind, s.data);
      ++inputs;
    }
    // (3) Mutants, for `seconds`.
    pwsim::SplitMix64 rng(seed);
    const auto t0 = std::chrono::steady_clock::now();
    while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < seconds) {
      const Seed& s = seeds[static_cast<size_t>(rng.below(seeds.size()))];
      run(s.kind, mutate(s.data, rng));
      ++inputs;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_replay: a loader threw something other than InputError (seed %llu): %s\n",
                 static_cast<unsigned long long>(seed), e.what());
    return 1;
  }
  std::filesystem::remove_all(dir);
  std::printf("fuzz_replay: %zu valid seeds loaded; %zu seeds and mutants, %llu inputs in %.1f s, seed %llu: "
              "no loader failed other than by InputError\n",
              valid, seeds.size(), static_cast<unsigned long long>(inputs), seconds,
              static_cast<unsigned long long>(seed));
  return 0;
}
