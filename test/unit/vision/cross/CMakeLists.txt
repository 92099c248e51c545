# The vision library and its unit tests alone, for a cross target (AArch64): the main build's
# test tree needs the host tools and a target GoogleTest, so this small project builds just
# core/exec, core/log, core/config, core/vision, drivers/linux and test/unit/vision with their own
# CMakeLists, and GoogleTest from Debian's sources (package googletest, /usr/src/googletest).
# Binaries are static, so they run directly under qemu-aarch64-static. Not part of the main build.
#
#   cmake -S test/unit/vision/cross -B build/aarch64-vision -G Ninja \
#         -DCMAKE_TOOLCHAIN_FILE=$PWD/toolchain/aarch64-linux-gnu.cmake -DCMAKE_BUILD_TYPE=Release
#   cmake --build build/aarch64-vision -j2
#   (cd build/aarch64-vision && ctest --output-on-failure)   # each test under qemu-aarch64-static
cmake_minimum_required(VERSION 3.25)
project(gatsbi_vision_cross LANGUAGES C CXX)

get_filename_component(GATSBI_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../../../.." ABSOLUTE)
# gatsbi_test() names the repository root through PROJECT_SOURCE_DIR (model path, working
# directory): point it there rather than at this folder.
set(PROJECT_SOURCE_DIR "${GATSBI_ROOT}")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(GATSBI_GTEST_SOURCE_DIR "/usr/src/googletest" CACHE PATH "GoogleTest sources (Debian package googletest)")

# GoogleTest first, with our warnings off for it.
set(BUILD_GMOCK OFF CACHE BOOL "" FORCE)
set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
add_subdirectory(${GATSBI_GTEST_SOURCE_DIR} googletest EXCLUDE_FROM_ALL)
target_compile_options(gtest PRIVATE -w)
target_compile_options(gtest_main PRIVATE -w)

add_compile_options(-Wall -Wextra -Wpedantic -Wno-missing-field-initializers)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-psabi)
endif()
add_link_options(-static)
find_package(Threads REQUIRED)

set(GATSBI_TESTS ON)
include(${GATSBI_ROOT}/cmake/gatsbi.cmake)
include_directories(${GATSBI_ROOT})
enable_testing()

# toml++ for core/config, exposed as in the top-level CMakeLists (its own folder: adding
# /usr/include to a cross build would shadow the target's libc headers).
find_path(TOMLPP_HEADERS_DIR toml++/toml.h REQUIRED PATHS /usr/include NO_CMAKE_FIND_ROOT_PATH)
set(TOMLPP_INCLUDE_DIR "${PROJECT_BINARY_DIR}/third_party_include")
file(MAKE_DIRECTORY "${TOMLPP_INCLUDE_DIR}")
file(CREATE_LINK "${TOMLPP_HEADERS_DIR}/toml++" "${TOMLPP_INCLUDE_DIR}/toml++" SYMBOLIC)
add_library(gatsbi_tomlpp INTERFACE)
target_include_directories(gatsbi_tomlpp SYSTEM INTERFACE ${TOMLPP_INCLUDE_DIR})
target_compile_definitions(gatsbi_tomlpp INTERFACE TOML_HEADER_ONLY=1 TOML_EXCEPTIONS=0)

add_subdirectory(${GATSBI_ROOT}/core/exec core/exec)
add_subdirectory(${GATSBI_ROOT}/core/log core/log)
add_subdirectory(${GATSBI_ROOT}/core/config core/config)
add_subdirectory(${GATSBI_ROOT}/core/vision core/vision)
add_subdirectory(${GATSBI_ROOT}/drivers/linux drivers/linux)
add_subdirectory(${GATSBI_ROOT}/test/unit/vision test/unit/vision)

# Milliseconds per 544×384 frame for each kernel set (a curiosity under an emulator).
add_executable(vision_frame_time frame_time.cpp)
target_link_libraries(vision_frame_time PRIVATE gatsbi_vision)
target_compile_definitions(vision_frame_time PRIVATE GATSBI_SOURCE_DIR="${GATSBI_ROOT}")
