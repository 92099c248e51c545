cmake_minimum_required(VERSION 3.25)
project(gatsbi VERSION 0.1.0 LANGUAGES C CXX)

# One build, several presets (CMakePresets.json): host (tests, tools, benchmarks),
# flight (release, fully static gatsbi), aarch64 (cross, fully static gatsbi), fuzz (clang).
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(GATSBI_TESTS "Build the unit, component and fuzz-regression tests" ON)
option(GATSBI_TOOLS "Build host tools and benchmarks" ON)
option(GATSBI_STATIC "Link gatsbi fully statically" OFF)
option(GATSBI_FUZZ "Build libFuzzer harnesses (clang only)" OFF)
set(GATSBI_TARGET_NAME "${CMAKE_SYSTEM_PROCESSOR}-linux" CACHE STRING "Target name reported by --version")

# Dependency prefix built by toolchain/bootstrap (libccd, FCL; OctoMap for aarch64).
if(NOT DEFINED GATSBI_DEPS_PREFIX)
  if(DEFINED ENV{GATSBI_DEPS})
    set(GATSBI_DEPS_PREFIX "$ENV{GATSBI_DEPS}/v1/${CMAKE_SYSTEM_PROCESSOR}")
  else()
    set(GATSBI_DEPS_PREFIX "/var/cache/gatsbi-deps/v1/${CMAKE_SYSTEM_PROCESSOR}")
  endif()
endif()
list(PREPEND CMAKE_PREFIX_PATH "${GATSBI_DEPS_PREFIX}")
if(CMAKE_CROSSCOMPILING)
  list(PREPEND CMAKE_PREFIX_PATH "${GATSBI_DEPS_PREFIX}/octomap/usr")
  set(octomap_DIR "${GATSBI_DEPS_PREFIX}/octomap/usr/share/octomap")
endif()

# Prefer static archives of our dependencies everywhere: the flight binary must be static, and
# tests should exercise the same objects.
set(CMAKE_FIND_LIBRARY_SUFFIXES .a ${CMAKE_FIND_LIBRARY_SUFFIXES})

add_compile_options(-Wall -Wextra -Wpedantic -Wno-missing-field-initializers)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-psabi)
endif()

if(GATSBI_FUZZ)
  # Instrument every library for coverage and sanitizers; harnesses add the libFuzzer main.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(octomap REQUIRED)
find_package(ccd REQUIRED)
find_package(fcl 0.7 REQUIRED)
find_path(TOMLPP_HEADERS_DIR toml++/toml.h REQUIRED PATHS /usr/include NO_CMAKE_FIND_ROOT_PATH)
# toml++ sits in /usr/include; adding that folder to a cross build would shadow the target's libc
# headers, so expose just toml++ through a folder of its own in the build tree.
set(TOMLPP_INCLUDE_DIR "${PROJECT_BINARY_DIR}/third_party_include")
file(MAKE_DIRECTORY "${TOMLPP_INCLUDE_DIR}")
file(CREATE_LINK "${TOMLPP_HEADERS_DIR}/toml++" "${TOMLPP_INCLUDE_DIR}/toml++" SYMBOLIC)
find_package(Threads REQUIRED)

# OctoMap's config exports shared and static targets; FCL's exported link interface names the
# shared one. Everything here links the static archives, so point FCL at them too.
add_library(gatsbi_octomap INTERFACE)
target_link_libraries(gatsbi_octomap INTERFACE octomap-static octomath-static)
set_target_properties(fcl PROPERTIES INTERFACE_LINK_LIBRARIES "ccd;Eigen3::Eigen;octomap-static;octomath-static")
# libccd's exported link interface is the full path of the libm it was configured against (the
# shared one for the cross build, which a static link refuses): plain -lm lets each link choose.
set_target_properties(ccd PROPERTIES IMPORTED_LINK_INTERFACE_LIBRARIES_RELEASE "m" IMPORTED_LINK_INTERFACE_LIBRARIES "m")

# toml++ is used header-only so that the same code builds for every target.
add_library(gatsbi_tomlpp INTERFACE)
target_include_directories(gatsbi_tomlpp SYSTEM INTERFACE ${TOMLPP_INCLUDE_DIR})
target_compile_definitions(gatsbi_tomlpp INTERFACE TOML_HEADER_ONLY=1 TOML_EXCEPTIONS=0)

include(cmake/gatsbi.cmake)
# Every include names its path from the root: #include "core/exec/clock.hpp".
include_directories(${PROJECT_SOURCE_DIR})

if(GATSBI_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()

add_subdirectory(core)
add_subdirectory(drivers)
add_subdirectory(firmware)
if(GATSBI_TOOLS)
  add_subdirectory(tools)
endif()
if(GATSBI_TESTS OR GATSBI_FUZZ)
  add_subdirectory(test)  # in the fuzz preset only the harnesses build (gatsbi_test is a no-op)
endif()
