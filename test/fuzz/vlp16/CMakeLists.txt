# libFuzzer harnesses for every VLP-16 parser of outside input. In the gcc build each one is also a
# <name>_replay ctest that runs the real captures and the committed seeds through the harness.
set(_lidar ${GATSBI_SHARED_DIR}/data/lidar)
set(_seeds ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
gatsbi_fuzzer(fuzz_vlp16_data_packet
  SOURCES fuzz_data_packet.cpp
  LIBS gatsbi_vlp16
  CORPUS ${_lidar} ${_seeds}/data_packet)
gatsbi_fuzzer(fuzz_vlp16_position
  SOURCES fuzz_position.cpp
  LIBS gatsbi_vlp16
  CORPUS ${_seeds}/position ${_lidar}/einride_vlp16-go_packet.bin)
gatsbi_fuzzer(fuzz_vlp16_pcap
  SOURCES fuzz_pcap.cpp
  LIBS gatsbi_vlp16
  CORPUS ${_lidar} ${_seeds}/pcap)
