// The independent sequential reference: a plain loop over screen-space
// points with the conventions' geometry, resampling and compositing, in
// double precision. It shares no code with the parallel variants beyond
// the classified fields and the rotation matrix (the definitions).
#pragma once

#include <string>

#include "classify.hpp"
#include "image.hpp"

namespace pwsim {

struct RaycastStats {
  uint64_t samples = 0;
  double wall_s = 0;
  double samples_per_s = 0;
};

// `termination` < 1: stop a ray once its opacity reaches it (early ray
// termination, as the variants do it); 1 = off.
Image raycast(const Classified& c, const Vec3& view_deg, const std::string& filter, RaycastStats* stats = nullptr,
              double termination = 1.0);

} // namespace pwsim
