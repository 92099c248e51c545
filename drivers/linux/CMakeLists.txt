# Every .cpp here belongs to gatsbi_linux (OS transports: files, clock, memory, sockets, serial
# ports). A glob, so that each transport registers itself by existing.
file(GLOB gatsbi_linux_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(gatsbi_linux STATIC ${gatsbi_linux_sources})
target_link_libraries(gatsbi_linux PUBLIC gatsbi_exec)
