gatsbi_test(mavlink_unit
  SOURCES
    alloc_counter.cpp
    captures_test.cpp
    crc_test.cpp
    encoder_test.cpp
    messages_test.cpp
    parser_test.cpp
    sha256_test.cpp
    signing_test.cpp
  LIBS gatsbi_mavlink)

# The contract's command line (CONTRACT.md: gatsbi-decode mavlink FILE [--tlog]) on the real captures.
if(TARGET gatsbi-decode)
  add_test(NAME mavlink_decode_tool_tlog
           COMMAND $<TARGET_FILE:gatsbi-decode> mavlink ${GATSBI_SHARED_DIR}/data/mavlink/ardusub_log_tools_small.tlog --tlog)
  set_tests_properties(mavlink_decode_tool_tlog PROPERTIES PASS_REGULAR_EXPRESSION
    "^\\{\"frames_by_msgid\": \\{\"0\": 1056, .*\"30\": 5245, .*\"322\": 14\\}, \"crc_fail\": 4, \"unknown_msgid\": 0, \"resync_bytes\": 311, \"v1\": 0, \"v2\": 35912, \"signed\": 0")
  add_test(NAME mavlink_decode_tool_raw
           COMMAND $<TARGET_FILE:gatsbi-decode> mavlink ${GATSBI_SHARED_DIR}/data/mavlink/node-mavlink_mavlink-v2-3412-packets.bin)
  set_tests_properties(mavlink_decode_tool_raw PROPERTIES PASS_REGULAR_EXPRESSION
    "^\\{\"frames_by_msgid\": \\{\"0\": 10, .*\"411\": 4\\}, \"crc_fail\": 0, \"unknown_msgid\": 0, \"resync_bytes\": 0, \"v1\": 0, \"v2\": 3412, \"signed\": 0")
  add_test(NAME mavlink_decode_tool_usage COMMAND $<TARGET_FILE:gatsbi-decode> mavlink)
  set_tests_properties(mavlink_decode_tool_usage PROPERTIES WILL_FAIL TRUE)
endif()

# The autopilot link state machine against a scripted fake autopilot over an in-memory cable.
gatsbi_test(mavlink_link_unit
  SOURCES
    alloc_counter.cpp
    link_test.cpp
  LIBS gatsbi_mavlink gatsbi_sim)
