# SITL world (host only): scenes, ray casting, ground-truth voxels and the inspection rule, and the
# emulated devices (VLP-16 packets, PX4-like autopilot over MAVLink bytes, inspection camera).
find_package(assimp REQUIRED)
add_library(gatsbi_sitl_world STATIC
  world.cpp
  stl.cpp
  mesh_io.cpp
  voxels.cpp
  scenes.cpp
  lidar.cpp
  autopilot.cpp
  camera.cpp)
target_include_directories(gatsbi_sitl_world PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gatsbi_sitl_world PUBLIC Eigen3::Eigen gatsbi_vlp16 gatsbi_mavlink gatsbi_exec gatsbi_inspect PRIVATE assimp::assimp)

# Report and benchmark of the world pieces (scene sizes, voxel counts, ray cast and render cost).
add_executable(gatsbi-sitl-world world_report.cpp)
target_link_libraries(gatsbi-sitl-world PRIVATE gatsbi_sitl_world)
set_target_properties(gatsbi-sitl-world PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)
