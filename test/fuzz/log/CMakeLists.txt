gatsbi_fuzzer(fuzz_log_reader SOURCES fuzz_log_reader.cpp LIBS gatsbi_log CORPUS test/fuzz/log/corpus)
# The program that generated the committed seed corpus (see make_seeds.cpp).
add_executable(log_fuzz_seeds make_seeds.cpp)
target_link_libraries(log_fuzz_seeds PRIVATE gatsbi_log)
