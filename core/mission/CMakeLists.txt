# gatsbi_mission: the GATSBI loop (observe, plan, check the first leg lazily, fly, capture, book)
# as a leg source, the frontier baseline, and the route source of precomputed routes.
# Platform-free: the flight side (arming, setpoints, camera) is firmware's mission executive.
add_library(gatsbi_mission STATIC planner.cpp route_source.cpp)
target_include_directories(gatsbi_mission PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gatsbi_mission PUBLIC gatsbi_inspect gatsbi_motion gatsbi_gtsp gatsbi_map gatsbi_exec gatsbi_config Eigen3::Eigen)
