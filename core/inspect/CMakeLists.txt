# gatsbi_inspect: the inspection rule, camera mounts, candidate viewpoints, inspection bookkeeping
# and the GTSP reductions. Platform-free: no files, no OS, no clock (time comes in as exec::Budget).
add_library(gatsbi_inspect STATIC view.cpp camera.cpp viewpoints.cpp gtsp_builder.cpp bookkeeping.cpp)
target_include_directories(gatsbi_inspect PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gatsbi_inspect PUBLIC gatsbi_map gatsbi_gtsp gatsbi_exec Eigen3::Eigen)
