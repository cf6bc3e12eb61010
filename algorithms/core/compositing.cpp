#include "compositing.hpp"

namespace pwsim {

namespace {

float opacity_of(const SampleRecord& s) { return s.opacity; }
float intensity_of(const SampleRecord& s) { return s.intensity; }
float opacity_of(const Voxel2& s) { return s.a; }
float intensity_of(const Voxel2& s) { return s.i; }

template <class Sample>
std::vector<ColumnCA> columns_of(const Layout& L, std::span<const Sample> ss, double termination,
                                 uint64_t* composited) {
  const uint32_t cols = L.sub[0] * L.sub[1];
  const bool ert = termination < 1.0;
  std::vector<ColumnCA> col(cols, ColumnCA{0, 0});
  uint64_t done = 0;
  for (uint32_t k = 0; k < cols; ++k) {
    float C = 0, A = 0;
    for (uint32_t z = 0; z < L.sub[2]; ++z) {
      if (ert && A >= termination)
        break;
      const Sample& smp = ss[z * cols + k];
      C += (1 - A) * opacity_of(smp) * intensity_of(smp);
      A += (1 - A) * opacity_of(smp);
      ++done;
    }
    col[k] = {C, A};
  }
  if (composited)
    *composited = done;
  return col;
}

} // namespace

std::vector<ColumnCA> composite_columns(const Layout& L, const std::vector<SampleRecord>& ss, double termination,
                                        uint64_t* composited) {
  return columns_of(L, std::span<const SampleRecord>(ss), termination, composited);
}

std::vector<ColumnCA> composite_columns(const Layout& L, std::span<const Voxel2> ss, double termination,
                                        uint64_t* composited) {
  return columns_of(L, ss, termination, composited);
}

void combine_columns(std::span<ColumnCA> front, std::span<const ColumnCA> back, double termination) {
  const bool ert = termination < 1.0;
  for (size_t i = 0; i < front.size(); ++i) {
    if (ert && front[i].a >= termination)
      continue; // the ray has terminated in front
    front[i].c += (1 - front[i].a) * back[i].c;
    front[i].a += (1 - front[i].a) * back[i].a;
  }
}

Image image_from_roots(const Layout& L, const std::vector<std::vector<ColumnCA>>& col) {
  const uint32_t cols = L.sub[0] * L.sub[1];
  Image img(L.vol[0], L.vol[1]);
  for (uint32_t by = 0; by < L.blocks[1]; ++by)
    for (uint32_t bx = 0; bx < L.blocks[0]; ++bx) {
      const uint32_t p = L.pe_of_block(bx, by, 0);
      for (uint32_t k = 0; k < cols; ++k) {
        const uint32_t x = bx * L.sub[0] + k % L.sub[0], y = by * L.sub[1] + k / L.sub[0];
        if (x < L.vol[0] && y < L.vol[1]) // padded blocks have columns beyond the image
          img.set(x, y, col[p][k].c, col[p][k].a);
      }
    }
  return img;
}


} // namespace pwsim
