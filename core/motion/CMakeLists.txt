# gatsbi_motion: RRT*, collision checking (fast voxel path + FCL authority), path shortening,
# time parameterisation, lazy edge evaluation. Platform-free: no files, no clocks, no OS headers;
# time comes in through exec::Budget (and an optional exec::Clock for budget splits).
add_library(gatsbi_motion STATIC
  occupancy.cpp
  collision_checker.cpp
  fcl_checker.cpp
  node_grid.cpp
  rrt_star.cpp
  shortcut.cpp
  trajectory.cpp
  planner.cpp
  lazy_edges.cpp)
target_include_directories(gatsbi_motion PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gatsbi_motion PUBLIC gatsbi_exec gatsbi_gtsp PRIVATE fcl gatsbi_octomap)
