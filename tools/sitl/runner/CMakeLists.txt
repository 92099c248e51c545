# gatsbi-sitl: the lockstep SITL runner. It links the flight topology (gatsbi_firmware) and hands it
# simulated transports; it has no wiring of its own (DESIGN.md §2).
add_executable(gatsbi-sitl main.cpp leftovers.cpp)
target_link_libraries(gatsbi-sitl PRIVATE gatsbi_firmware gatsbi_sitl_world gatsbi_sitl_baselines gatsbi_global_arena)
target_compile_definitions(gatsbi-sitl PRIVATE GATSBI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(gatsbi-sitl PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)
