# gatsbi-sitl: the lockstep SITL runner. It links the flight topology (gatsbi_firmware) and hands it
# simulated transports; it has no wiring of its own (DESIGN.md §2).
# The leftovers classifier (result.json uninspected_bn_why) is a library of its own so that a unit
# test can check it on small worlds.
add_library(gatsbi_sitl_leftovers STATIC leftovers.cpp)
target_link_libraries(gatsbi_sitl_leftovers PUBLIC gatsbi_sitl_world gatsbi_inspect gatsbi_map)
add_executable(gatsbi-sitl main.cpp)
target_link_libraries(gatsbi-sitl PRIVATE gatsbi_sitl_leftovers gatsbi_firmware gatsbi_sitl_world gatsbi_sitl_baselines gatsbi_global_arena)
target_compile_definitions(gatsbi-sitl PRIVATE GATSBI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(gatsbi-sitl PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)
