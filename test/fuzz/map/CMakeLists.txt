gatsbi_fuzzer(fuzz_map_scan SOURCES fuzz_map_scan.cpp LIBS gatsbi_map CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
