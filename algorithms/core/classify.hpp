// Classification (docs/conventions.md): piecewise-linear opacity and intensity
// of the voxel value, then optional shading. Shading needs gradients and
// lights, and is computed only when the scene has a [shading] section.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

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
struct Shading {
  double ambient = 0.2;
  double diffuse = 0.8;
  std::vector<Light> lights;
};

struct Classified {
  Dims dims{0, 0, 0};
  bool byte_valued = false; // every voxel value a whole number in 0..255
  std::vector<float> opacity;
  std::vector<float> intensity;
};

Classified classify(const Volume& v, const TransferFunction& opacity, const TransferFunction& intensity,
                    const std::optional<Shading>& shading);

} // namespace pwsim
