// Classification (docs/conventions.md): piecewise-linear opacity and intensity
// of the voxel value, then optional shading. Shading needs gradients and
// lights, and is computed only when the scene has a [shading] section.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "host_team.hpp"
#include "volume.hpp"

namespace pwsim {

// (value, output) points, sorted by value; linear between points, clamped
// to the end points outside them.
struct TransferFunction {
  std::vector<std::pair<double, double>> points;
  double operator()(double value) const;
};

struct Light {
  Vec3 direction{0, 0, -1}; // towards the light, object space, normalised on use
  double intensity = 1.0;
};

// Lambert shading of the classified intensity with central-difference
// gradients of the voxel value: i' = i * (ambient + diffuse * sum_l I_l
// max(0, n . L_l)), n = -grad / |grad| (0 where |grad| = 0).
//
// mode "pre" shades every voxel once with its own normal, before the frames
// (charged to pre-processing). mode "table" is the look-up-table shading the
// paper names: each voxel's normal is quantised once to an index
// (normal_bits: the octahedral map of the sphere, 2^(bits/2) cells a side),
// every frame rebuilds a lighting table of one entry per index (plus one
// for a zero gradient: ambient only) and every sample tap looks its voxel's
// index up. Its image is the pre-shaded one with quantised normals.
struct Shading {
  double ambient = 0.2;
  double diffuse = 0.8;
  std::vector<Light> lights;
  std::string mode = "pre"; // or "table"
  uint32_t normal_bits = 8; // table: even, 4..16
  bool table() const { return mode == "table"; }
  // Entries of the lighting table: 2^normal_bits, plus the zero-gradient one.
  uint32_t table_entries() const { return (1u << normal_bits) + 1; }
};

// Table shading's normal quantisation: the index of unit normal n, and the
// normal an index stands for (the centre of its cell). `side` = 2^(bits/2).
uint32_t normal_index(const Vec3& n, uint32_t side);
Vec3 normal_of_index(uint32_t index, uint32_t side);

struct Classified {
  Dims dims{0, 0, 0};
  bool byte_valued = false; // every voxel value a whole number in 0..255
  std::vector<float> opacity;
  std::vector<float> intensity;
  // Without shading, a byte-valued voxel's pair is a function of its value
  // alone: `code` then holds every voxel's value (else it is empty), and
  // code_opacity[b], code_intensity[b] are the floats above of a voxel of
  // value b, bit for bit. The PE blocks keep these bytes instead of the
  // floats (PeBlocks), an eighth of the memory.
  std::vector<uint8_t> code;
  std::array<float, 256> code_opacity{}, code_intensity{};
  bool coded() const { return !code.empty(); }
  // The code whose pair is (0, 0) bit for bit (what a zero padding reads),
  // or -1 when there is none.
  int code_of_zero() const;
};

// What a caller reads of a classification: the pairs (opacity, intensity)
// of every voxel; or the codes alone when there are codes (Classified::code)
// and one of them is (0, 0) (the PE blocks then need nothing else), the
// pairs otherwise.
enum class ClassifyFor { pairs, codes_when_they_do };

// Whether every voxel value is a whole number in 0..255
// (Classified::byte_valued), on `team` (may be nullptr).
bool volume_byte_valued(const Volume& v, HostTeam* team = nullptr);

// `team` (may be nullptr): threads that may share the passes (each part
// writes its own voxels; the result is the same).
Classified classify(const Volume& v, const TransferFunction& opacity, const TransferFunction& intensity,
                    const std::optional<Shading>& shading, HostTeam* team = nullptr,
                    ClassifyFor want = ClassifyFor::pairs);

} // namespace pwsim
