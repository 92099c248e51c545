# Every parser of outside input gets a fuzzer; in the gcc build each becomes a *_replay ctest that
# runs the real captures and the committed seeds through the same entry point. The seeds in corpus/
# come from make_seeds.py (independent CRC and hashlib signatures, fuzz key 00..1f).
set(_mavlink_corpus ${GATSBI_SHARED_DIR}/data/mavlink ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
gatsbi_fuzzer(mavlink_parser_fuzz SOURCES parser_fuzz.cpp LIBS gatsbi_mavlink CORPUS ${_mavlink_corpus})
gatsbi_fuzzer(mavlink_signed_fuzz SOURCES signed_fuzz.cpp LIBS gatsbi_mavlink CORPUS ${_mavlink_corpus})
gatsbi_fuzzer(mavlink_messages_fuzz SOURCES messages_fuzz.cpp LIBS gatsbi_mavlink CORPUS ${_mavlink_corpus})
