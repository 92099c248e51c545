# gatsbi: the flight executive. The topology and start-up are a library so that the SITL runner
# (tools/) links the very same wiring with simulated transports.
if(GATSBI_STATIC)
  set(GATSBI_STATIC_BOOL true)
else()
  set(GATSBI_STATIC_BOOL false)
endif()
# version.cpp carries `git describe`, refreshed at every build (version.cmake).
set(GATSBI_VERSION_ARGS -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DINPUT=${CMAKE_CURRENT_SOURCE_DIR}/version.cpp.in
    -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/version.cpp -DPROJECT_VERSION=${PROJECT_VERSION}
    -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE} -DGATSBI_TARGET_NAME=${GATSBI_TARGET_NAME} -DGATSBI_STATIC_BOOL=${GATSBI_STATIC_BOOL})
execute_process(COMMAND ${CMAKE_COMMAND} ${GATSBI_VERSION_ARGS} -P ${CMAKE_CURRENT_SOURCE_DIR}/version.cmake)
add_custom_target(gatsbi_version COMMAND ${CMAKE_COMMAND} ${GATSBI_VERSION_ARGS} -P ${CMAKE_CURRENT_SOURCE_DIR}/version.cmake
                  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/version.cpp VERBATIM)

add_library(gatsbi_firmware STATIC topology.cpp setup.cpp self_test.cpp flight_tasks.cpp waypoint_mission.cpp map_integrate.cpp detector_setup.cpp ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
target_link_libraries(gatsbi_firmware PUBLIC gatsbi_exec gatsbi_config gatsbi_log gatsbi_linux gatsbi_sim gatsbi_mavlink gatsbi_vlp16 gatsbi_map gatsbi_mission gatsbi_vision
                      fcl gatsbi_octomap Eigen3::Eigen)
add_dependencies(gatsbi_firmware gatsbi_version)

add_executable(gatsbi main.cpp)
target_link_libraries(gatsbi PRIVATE gatsbi_firmware gatsbi_global_arena)
if(GATSBI_STATIC)
  target_link_options(gatsbi PRIVATE -static)
endif()
