add_library(gatsbi_map STATIC
  semantic_map.cpp map_queries.cpp map_memory.cpp map_export.cpp semantic_octree.cpp segmentation.cpp morton.cpp)
target_include_directories(gatsbi_map PUBLIC ${PROJECT_SOURCE_DIR})
# The ray set-up must round as OctoMap's does (no fused multiply-adds, also in the AVX-512 walk).
target_compile_options(gatsbi_map PRIVATE -ffp-contract=off)
target_link_libraries(gatsbi_map PUBLIC gatsbi_octomap Eigen3::Eigen gatsbi_exec)
