add_library(gatsbi_log STATIC crc32.cpp format.cpp schema.cpp writer.cpp reader.cpp)
target_include_directories(gatsbi_log PUBLIC ${PROJECT_SOURCE_DIR})
