add_library(gatsbi_map STATIC
  semantic_map.cpp map_queries.cpp map_memory.cpp map_export.cpp semantic_octree.cpp segmentation.cpp morton.cpp)
target_include_directories(gatsbi_map PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gatsbi_map PUBLIC gatsbi_octomap Eigen3::Eigen gatsbi_exec)
