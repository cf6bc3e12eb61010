#pragma once
#include <optional>
#include <string>
#include "octree_nodes.hpp"
namespace pwsim {
std::optional<OctreeVariant> find_octree_variant(const std::string& name);
}
