# One file per suite (<suite>_bench.cpp); each subsystem's suite links what it needs below.
file(GLOB gatsbi_bench_suites CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
add_executable(gatsbi-bench main.cpp ${gatsbi_bench_suites})
target_link_libraries(gatsbi-bench PRIVATE gatsbi_exec gatsbi_linux)
target_link_libraries(gatsbi-bench PRIVATE gatsbi_gtsp)
target_link_libraries(gatsbi-bench PRIVATE gatsbi_map)
target_link_libraries(gatsbi-bench PRIVATE gatsbi_vlp16)
# rrt suite: our planner against OMPL 1.5's RRTstar. OMPL (Debian libompl-dev, a shared library)
# is linked into gatsbi-bench only; nothing in core/ or firmware/ sees it.
find_package(ompl REQUIRED)
target_link_libraries(gatsbi-bench PRIVATE gatsbi_motion ${OMPL_LIBRARIES})
target_include_directories(gatsbi-bench SYSTEM PRIVATE ${OMPL_INCLUDE_DIR})
# ... on the SITL scenes too: their ground-truth voxelisation is the map the rrt problems plan on.
target_link_libraries(gatsbi-bench PRIVATE gatsbi_sitl_world)
# vision: the crack detector; JPEG/PNG decoding through tools/crackdet (host only, libjpeg/libpng).
target_link_libraries(gatsbi-bench PRIVATE gatsbi_vision gatsbi_crack_imageio)
target_compile_definitions(gatsbi-bench PRIVATE GATSBI_VISION_MODEL="${PROJECT_SOURCE_DIR}/models/crackdet-v1.gcm")
