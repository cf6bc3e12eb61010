# The base both layers share: the error types that decide the exit status
# (header only, no SimGrid).
add_library(pwsim_base INTERFACE)
target_include_directories(pwsim_base INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/base)

add_library(pwsim_model
  topology.cpp
  router_schedule.cpp
  patterns.cpp
  platform_spec.cpp
  platform_params.cpp
  network_shapes.cpp
  dragonfly_links.cpp
  platform_units.cpp
  machine_change.cpp
  stats.cpp
  timeline.cpp
  tracing.cpp
  machine.cpp
  mimd_machine.cpp
  fast_network.cpp
  simgrid_settings.cpp
  simulation.cpp
  lean_xnet.cpp
  netbench.cpp
)
target_include_directories(pwsim_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pwsim_model PUBLIC pwsim_base PkgConfig::SIMGRID nlohmann_json::nlohmann_json pugixml::pugixml)
