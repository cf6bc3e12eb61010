cmake_minimum_required(VERSION 3.22)
project(pwsim VERSION 0.1.0 LANGUAGES CXX)

# Release by default: the simulator is benchmarked; tests run the same build.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
# The libraries are linked into the commands' module (cli/CMakeLists.txt).
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Precise floating point: never fast-math (it breaks the numeric tests).
add_compile_options(-Wall -Wextra -Wpedantic -fno-fast-math)
set(CMAKE_CXX_FLAGS_RELEASE "-O2")

option(PWSIM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(PWSIM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

option(PWSIM_FUZZ "Build the libFuzzer target of the loaders (clang only; tools/fuzz.sh)" OFF)
if(PWSIM_FUZZ)
  # Instrument everything for coverage; only the target links libFuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(SIMGRID REQUIRED IMPORTED_TARGET simgrid)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(pugixml REQUIRED)

add_subdirectory(model)
add_subdirectory(algorithms)
add_subdirectory(cli)
if(PWSIM_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

include(CTest)
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
