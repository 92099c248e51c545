# VLP-16 protocol: data and position packets, pcap / raw capture reading, scan assembly.
# Bytes in, points out: no sockets, files or clocks, so the same code runs in flight, SITL and fuzzing.
add_library(gatsbi_vlp16 STATIC
  decoder.cpp
  position.cpp
  pcap.cpp
  capture.cpp
  scan.cpp)
target_include_directories(gatsbi_vlp16 PUBLIC ${PROJECT_SOURCE_DIR})
