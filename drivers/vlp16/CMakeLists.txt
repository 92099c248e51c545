# VLP-16 protocol: data and position packets, pcap / raw capture reading, scan assembly.
# Bytes in, points out: no sockets, files or clocks, so the same code runs in flight, SITL and fuzzing.
add_library(gatsbi_vlp16 STATIC
  decoder.cpp
  position.cpp
  pcap.cpp
  capture.cpp
  scan.cpp)
target_include_directories(gatsbi_vlp16 PUBLIC ${PROJECT_SOURCE_DIR})
# The lidar_rx shell: drains exec::Datagram endpoints (still no sockets here) into the decoder and
# the assembler; the scheduler task wrapper needs the exec interfaces.
target_sources(gatsbi_vlp16 PRIVATE receiver.cpp)
target_link_libraries(gatsbi_vlp16 PUBLIC gatsbi_exec)
