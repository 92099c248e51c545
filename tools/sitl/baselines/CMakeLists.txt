# SITL baselines (host only): the ground-truth oracle and the SIP-style planner of issue #7, each a
# whole mission::Route planned before take-off; and a small report tool.
add_library(gatsbi_sitl_baselines STATIC common.cpp oracle.cpp sip.cpp)
target_include_directories(gatsbi_sitl_baselines PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gatsbi_sitl_baselines PUBLIC gatsbi_sitl_world gatsbi_gtsp gatsbi_motion gatsbi_inspect gatsbi_exec Eigen3::Eigen)

# build/<preset>/tools/gatsbi-sitl-baselines [--scene NAME|all] ...: one JSON line per scene and planner.
add_executable(gatsbi-sitl-baselines report_main.cpp)
target_link_libraries(gatsbi-sitl-baselines PRIVATE gatsbi_sitl_baselines)
set_target_properties(gatsbi-sitl-baselines PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)
