gatsbi_test(log_unit_test
  SOURCES format_test.cpp records_test.cpp writer_test.cpp reader_test.cpp corpus_test.cpp
  LIBS gatsbi_log gatsbi_alloc_counter gatsbi_exec)
