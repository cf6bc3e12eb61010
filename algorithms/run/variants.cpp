#include "variants.hpp"
namespace pwsim {
std::optional<OctreeVariant> find_octree_variant(const std::string& name) {
  if (name == "1")
    return OctreeVariant{name, Condensation::none, false, Balancing::none};
  if (name == "2")
    return OctreeVariant{name, Condensation::one_level, true, Balancing::static_slack};
  if (name == "3")
    return OctreeVariant{name, Condensation::none, true, Balancing::static_slack};
  if (name == "4")
    return OctreeVariant{name, Condensation::full, true, Balancing::none};
  if (name == "5")
    return OctreeVariant{name, Condensation::full, true, Balancing::static_slack};
  if (name == "dynamic")
    return OctreeVariant{name, Condensation::full, true, Balancing::dynamic};
  return std::nullopt;
}

}
