# libFuzzer harness for the SITL world's own mesh parsing (STL binary and ASCII). The reader's
# sources are compiled in directly: the fuzz preset builds without tools/, and the reader needs no
# assimp. In the gcc build it is also a ctest replaying the seeds and the shared STL scene.
gatsbi_fuzzer(fuzz_sitl_world_stl
  SOURCES fuzz_stl.cpp
          ${PROJECT_SOURCE_DIR}/tools/sitl/world/stl.cpp
          ${PROJECT_SOURCE_DIR}/tools/sitl/world/world.cpp
  LIBS Eigen3::Eigen
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/stl ${GATSBI_SHARED_DIR}/data/scenes/meshFlat.stl)
