add_library(gatsbi_log_tool STATIC log_csv.cpp)
target_link_libraries(gatsbi_log_tool PUBLIC gatsbi_log)

add_executable(gatsbi-log main.cpp)
target_link_libraries(gatsbi-log PRIVATE gatsbi_log_tool)
# The contract names build/<preset>/tools/gatsbi-log.
set_target_properties(gatsbi-log PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)
