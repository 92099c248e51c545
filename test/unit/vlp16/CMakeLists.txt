gatsbi_test(vlp16_tests
  SOURCES reference_test.cpp decoder_test.cpp position_test.cpp pcap_test.cpp scan_test.cpp
  LIBS gatsbi_vlp16)

# The per-packet path must not allocate: this binary counts every global operator new.
gatsbi_test(vlp16_alloc_test
  SOURCES alloc_test.cpp
  LIBS gatsbi_vlp16 gatsbi_alloc_counter)

# gatsbi-decode vlp16 against the reference CSVs, byte for byte.
if(TARGET gatsbi-decode)
  gatsbi_test(vlp16_decode_tool_test
    SOURCES decode_tool_test.cpp
    LIBS gatsbi_vlp16)
  add_dependencies(vlp16_decode_tool_test gatsbi-decode)
  target_compile_definitions(vlp16_decode_tool_test PRIVATE GATSBI_DECODE_TOOL="$<TARGET_FILE:gatsbi-decode>")
endif()

# The lidar_rx shell over in-memory datagram links; counts allocations in the receive path.
gatsbi_test(vlp16_receiver_test
  SOURCES receiver_test.cpp
  LIBS gatsbi_vlp16 gatsbi_sim gatsbi_alloc_counter)
