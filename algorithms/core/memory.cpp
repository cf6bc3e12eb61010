#include "memory.hpp"

#include "errors.hpp"

namespace pwsim {

MemoryUse frame_memory(const Layout& L, int64_t h, bool byte_valued, uint64_t extra) {
  MemoryUse u;
  const uint64_t ext = uint64_t(L.sub[0] + 2 * h) * (L.sub[1] + 2 * h) * (L.sub[2] + 2 * h);
  u.block = ext * (byte_valued ? 1 : 4);
  u.table = byte_valued ? 256 * 8 : 0;
  u.samples = uint64_t{L.voxels_per_pe()} * 8;
  u.columns = uint64_t{L.sub[0]} * L.sub[1] * 8;
  u.extra = extra;
  return u;
}

void check_memory(uint64_t pe_memory_bytes, const std::string& platform_file, const MemoryUse& u,
                  const std::string& what, const std::string& note) {
  if (u.total() <= pe_memory_bytes)
    return;
  throw InputError(what + " needs " + std::to_string(u.total()) + " bytes on its fullest PE" + note + " (block with halo " +
                   std::to_string(u.block) + ", classification table " + std::to_string(u.table) + ", samples " +
                   std::to_string(u.samples) + ", columns " + std::to_string(u.columns) + ", octree and pending " +
                   std::to_string(u.extra) + ") but " + platform_file + " gives pe_memory_bytes = " +
                   std::to_string(pe_memory_bytes) + "; use a smaller volume or [render] halo, or more PEs");
}

void check_mimd_memory(uint64_t pe_memory_bytes, const std::string& platform_file, const MemoryUse& u,
                       const std::string& filter_and_halo, const std::string& note) {
  if (u.total() > pe_memory_bytes)
    throw InputError("the frame" + filter_and_halo + " needs " + std::to_string(u.total()) + " bytes on a PE" + note +
                     " but " + platform_file + " gives pe_memory_bytes = " + std::to_string(pe_memory_bytes));
}

} // namespace pwsim
