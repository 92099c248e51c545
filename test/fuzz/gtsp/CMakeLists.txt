# The GTSP-LIB reader takes files from outside: fuzz it, seeded with the whole benchmark library
# (every format trap it has) and a few small hand-made files.
gatsbi_fuzzer(gtsp_reader_fuzzer SOURCES gtsplib_fuzzer.cpp LIBS gatsbi_gtsp
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus ${GATSBI_SHARED_DIR}/data/gtsplib)
