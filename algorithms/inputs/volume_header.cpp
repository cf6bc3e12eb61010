// What a volume's header, or a built-in's name, says before its voxels are
// read (peek_volume): a refusal that needs only the dims comes before the
// read. Every doubt is "cannot say" (nullopt): the load then says what is
// wrong, in the words it always used.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <filesystem>
#include <fstream>

#include <nifti/nifti1_io.h>
#include <teem/nrrd.h>

#include "quiet_stderr.hpp"
#include "volume_io.hpp"

namespace pwsim {

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The loaders' own limit (volume_io.cpp): more is refused by the load.
constexpr uint64_t max_voxels = uint64_t{1} << 30;

std::optional<VolumeHeader> checked(const Dims& d, std::optional<bool> byte_valued) {
  for (uint32_t x : d)
    if (x == 0)
      return std::nullopt;
  if (uint64_t{d[0]} * d[1] * d[2] > max_voxels)
    return std::nullopt;
  return VolumeHeader{d, byte_valued};
}

uint64_t file_size(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    return 0;
  const auto n = std::filesystem::file_size(path, ec);
  return ec ? 0 : n;
}

std::optional<VolumeHeader> peek_raw(const std::string& path, const RawFormat& f) {
  const uint64_t ts = f.type == "uint8" ? 1 : f.type == "uint16" ? 2 : f.type == "float32" ? 4 : 0;
  if (ts == 0 || file_size(path) != uint64_t{f.dims[0]} * f.dims[1] * f.dims[2] * ts)
    return std::nullopt; // the load names the file, the dims or the type
  return checked(f.dims, f.type == "uint8" ? std::optional<bool>(true) : std::nullopt);
}

// VolPack .den: map_len (16-bit words 25..27) in the byte order the version word gives.
std::optional<VolumeHeader> peek_den(const std::string& path) {
  constexpr size_t header = 29 * 2 + 4;
  std::ifstream in(path, std::ios::binary);
  unsigned char b[header];
  if (!in.read(reinterpret_cast<char*>(b), header))
    return std::nullopt;
  const auto u16 = [&](size_t i, bool swap) {
    const uint16_t lo = b[2 * i], hi = b[2 * i + 1];
    return swap ? static_cast<uint16_t>((lo << 8) | hi) : static_cast<uint16_t>((hi << 8) | lo);
  };
  const bool swap = u16(0, false) != 1;
  if (u16(0, swap) != 1)
    return std::nullopt;
  const Dims d{u16(25, swap), u16(26, swap), u16(27, swap)};
  if (file_size(path) < header + uint64_t{d[0]} * d[1] * d[2])
    return std::nullopt;
  return checked(d, true);
}

std::optional<VolumeHeader> peek_nifti(const std::string& path) {
  if (file_size(path) == 0)
    return std::nullopt;
  nifti_set_debug_level(0);
  QuietStderr quiet;
  int swapped = 0;
  nifti_1_header* h = nifti_read_header(path.c_str(), &swapped, 1);
  if (!h)
    return std::nullopt;
  const short dim0 = h->dim[0], nx = h->dim[1], ny = h->dim[2], nz = h->dim[3], nt = h->dim[4];
  const short type = h->datatype;
  const bool scaled = h->scl_slope != 0 && (h->scl_slope != 1 || h->scl_inter != 0);
  std::free(h);
  if (dim0 < 3 || nx <= 0 || ny <= 0 || nz <= 0 || (dim0 > 3 && nt > 1))
    return std::nullopt;
  const Dims d{static_cast<uint32_t>(nx), static_cast<uint32_t>(ny), static_cast<uint32_t>(nz)};
  return checked(d, type == DT_UINT8 && !scaled ? std::optional<bool>(true) : std::nullopt);
}

std::optional<VolumeHeader> peek_nrrd(const std::string& path) {
  if (file_size(path) == 0)
    return std::nullopt;
  Nrrd* nrrd = nrrdNew();
  NrrdIoState* nio = nrrdIoStateNew();
  nrrdIoStateSet(nio, nrrdIoStateSkipData, 1);
  std::optional<VolumeHeader> out;
  const bool read = nrrdLoad(nrrd, path.c_str(), nio) == 0;
  if (!read)
    free(biffGetDone(NRRD)); // the load says it
  if (read && nrrd->dim == 3 && nrrd->axis[0].size <= UINT32_MAX &&
      nrrd->axis[1].size <= UINT32_MAX && nrrd->axis[2].size <= UINT32_MAX) {
    const Dims d{static_cast<uint32_t>(nrrd->axis[0].size), static_cast<uint32_t>(nrrd->axis[1].size),
                 static_cast<uint32_t>(nrrd->axis[2].size)};
    out = checked(d, nrrd->type == nrrdTypeUChar ? std::optional<bool>(true) : std::nullopt);
  }
  nrrdNuke(nrrd);
  nrrdIoStateNix(nio);
  return out;
}

} // namespace

std::optional<VolumeHeader> peek_volume(const std::string& source, const RawFormat& raw) {
  if (is_builtin_volume(source)) {
    // "box64": a cube of the trailing number's side; box and ball hold 0
    // and 255 only, Marschner-Lobb and the down-sampled heads any value.
    const size_t digits = source.find_first_of("0123456789");
    const auto n = static_cast<uint32_t>(std::stoul(source.substr(digits)));
    const std::string kind = source.substr(0, digits);
    return checked({n, n, n}, kind == "box" || kind == "ball" ? std::optional<bool>(true) : std::nullopt);
  }
  if (ends_with(source, ".raw"))
    return peek_raw(source, raw);
  if (ends_with(source, ".nrrd") || ends_with(source, ".nhdr"))
    return peek_nrrd(source);
  if (ends_with(source, ".nii") || ends_with(source, ".nii.gz"))
    return peek_nifti(source);
  if (ends_with(source, ".den"))
    return peek_den(source);
  return std::nullopt;
}

} // namespace pwsim
