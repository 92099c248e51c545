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

# The autopilot link state machine (heartbeat, link health, commands with retries, setpoint
# stream, NED <-> ENU). Still platform-free: it is handed an exec::ByteStream and the time.
target_sources(gatsbi_mavlink PRIVATE link.cpp)
target_link_libraries(gatsbi_mavlink PUBLIC gatsbi_exec)
