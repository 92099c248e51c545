# gatsbi: the flight executive. The topology and start-up are a library so that the SITL runner
# (tools/) links the very same wiring with simulated transports.
execute_process(COMMAND git describe --always --dirty --tags WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE GATSBI_GIT_DESCRIBE OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT GATSBI_GIT_DESCRIBE)
  set(GATSBI_GIT_DESCRIBE "unknown")
endif()
if(GATSBI_STATIC)
  set(GATSBI_STATIC_BOOL true)
else()
  set(GATSBI_STATIC_BOOL false)
endif()
configure_file(version.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/version.cpp @ONLY)

add_library(gatsbi_firmware STATIC topology.cpp setup.cpp self_test.cpp flight_tasks.cpp waypoint_mission.cpp map_integrate.cpp detector_setup.cpp ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
target_link_libraries(gatsbi_firmware PUBLIC gatsbi_exec gatsbi_config gatsbi_log gatsbi_linux gatsbi_sim gatsbi_mavlink gatsbi_vlp16 gatsbi_map gatsbi_mission gatsbi_vision
                      fcl gatsbi_octomap Eigen3::Eigen)

add_executable(gatsbi main.cpp)
target_link_libraries(gatsbi PRIVATE gatsbi_firmware gatsbi_global_arena)
if(GATSBI_STATIC)
  target_link_options(gatsbi PRIVATE -static)
endif()
