// The shapes of SimGrid's parametric cluster topologies, as the MIMD
// platform properties give them (torus_dims, fat_tree_parameters,
// dragonfly_parameters): pure parsers, nothing if the text is not well formed.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace pwsim {

// torus_dims: three integers x,y,z from 2 to 1024.
std::optional<std::array<uint32_t, 3>> parse_torus_dims(const std::string& t);

// fat_tree_parameters: LEVELS;DOWN;UP;COUNT, LEVELS from 1 to 8, each list
// LEVELS integers from 1 to 64. The DOWN list.
std::optional<std::vector<uint32_t>> parse_fat_tree_down(const std::string& t);

// dragonfly_parameters: GROUPS,LINKS;CHASSIS,LINKS;ROUTERS,LINKS;NODES, as
// SimGrid's DRAGONFLY cluster reads its topo_parameters, every number from 1
// to 1024. {groups, chassis per group, routers per chassis, nodes per
// router} (their product is the number of nodes).
std::optional<std::array<uint32_t, 4>> parse_dragonfly_shape(const std::string& t);

} // namespace pwsim
