gatsbi_test(config_test
  SOURCES config_test.cpp schedule_test.cpp docs_test.cpp
  LIBS gatsbi_config GTest::gmock)
