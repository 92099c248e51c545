# MAVLink 2 framing, CRC, signing and the typed message subset: bytes in, frames out.
# No OS headers and no allocation, so the same objects run on a serial port, a capture and a fuzzer.
add_library(gatsbi_mavlink STATIC
  crc.cpp
  encoder.cpp
  message_table.cpp
  messages.cpp
  parser.cpp
  sha256.cpp
  signing.cpp)
target_include_directories(gatsbi_mavlink PUBLIC ${PROJECT_SOURCE_DIR})
