add_executable(gatsbi-decode main.cpp vlp16_cmd.cpp mavlink_cmd.cpp)
target_include_directories(gatsbi-decode PRIVATE ${PROJECT_SOURCE_DIR})
# Owners of vlp16_cmd.cpp / mavlink_cmd.cpp add their library here, one line each.
target_link_libraries(gatsbi-decode PRIVATE gatsbi_vlp16)
target_link_libraries(gatsbi-decode PRIVATE gatsbi_mavlink)
