# Cross toolchain for aarch64 Linux with Debian's g++-aarch64-linux-gnu.
# CMAKE_FIND_ROOT_PATH includes /usr/aarch64-linux-gnu so that libm and friends are found
# (libccd's configure fails without it), plus the dependency cache for libccd, FCL and OctoMap.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
if(NOT DEFINED GATSBI_DEPS_PREFIX)
  if(DEFINED ENV{GATSBI_DEPS})
    set(GATSBI_DEPS_PREFIX "$ENV{GATSBI_DEPS}/v1/aarch64")
  else()
    set(GATSBI_DEPS_PREFIX "/var/cache/gatsbi-deps/v1/aarch64")
  endif()
endif()
set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu ${GATSBI_DEPS_PREFIX} ${GATSBI_DEPS_PREFIX}/octomap
    ${CMAKE_INSTALL_PREFIX})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64-static -L /usr/aarch64-linux-gnu)
