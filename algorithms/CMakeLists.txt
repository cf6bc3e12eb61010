# The algorithm layers, each a library of its own (docs/architecture.md):
#   core    the pure rendering maths: geometry, layout, octree, sampling,
#           compositing, ray caster, images. Nothing of model/, no SimGrid.
#   inputs  scenes and volumes from files and built-ins.
#   simd    the variants as SIMD programs on the lock-step machine model.
#   mimd    the variants as per-PE programs on the MIMD machine model.
#   run     the variant registry, the run driver and its report.

# Debian's OpenImageIO CMake config insists on the tools package; pkg-config does not.
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
# Debian's NIFTI CMake config names files that are not installed.
find_library(NIFTIIO_LIBRARY niftiio REQUIRED)
find_library(ZNZ_LIBRARY znz REQUIRED)
find_library(TEEM_LIBRARY teem PATHS /usr/lib REQUIRED)
find_package(tomlplusplus REQUIRED)

add_library(pwsim_core
  core/geometry.cpp
  core/layout.cpp
  core/classify.cpp
  core/octree.cpp
  core/octree_nodes.cpp
  core/sampling.cpp
  core/compositing.cpp
  core/memory.cpp
  core/step_schedule.cpp
  core/raycast.cpp
  core/image.cpp
  core/figures.cpp
  core/balance_plan.cpp
  core/mimd_balance_plan.cpp
)
target_include_directories(pwsim_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/core)
target_link_libraries(pwsim_core PUBLIC pwsim_base PRIVATE PkgConfig::OIIO)

add_library(pwsim_inputs inputs/volume_io.cpp inputs/scene.cpp)
target_include_directories(pwsim_inputs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/inputs)
target_include_directories(pwsim_inputs SYSTEM PRIVATE /usr/include/nifti)
target_link_libraries(pwsim_inputs PUBLIC pwsim_core
  PRIVATE ${NIFTIIO_LIBRARY} ${ZNZ_LIBRARY} ${TEEM_LIBRARY} tomlplusplus::tomlplusplus)

add_library(pwsim_simd simd/machine_kernels.cpp simd/variant0.cpp simd/octree_variants.cpp)
target_include_directories(pwsim_simd PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/simd)
target_link_libraries(pwsim_simd PUBLIC pwsim_core pwsim_model)

add_library(pwsim_mimd mimd/mimd_render.cpp)
target_include_directories(pwsim_mimd PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/mimd)
target_link_libraries(pwsim_mimd PUBLIC pwsim_core pwsim_model)

add_library(pwsim_run run/variants.cpp run/run_result.cpp run/report.cpp run/render.cpp run/report_diff.cpp)
target_include_directories(pwsim_run PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/run)
target_link_libraries(pwsim_run PUBLIC pwsim_inputs pwsim_simd pwsim_mimd)

# Everything the program and the tests link.
add_library(pwsim_algorithms INTERFACE)
target_link_libraries(pwsim_algorithms INTERFACE pwsim_run)
