# The configuration loaders get text from operators: fuzz them. Seeds: the shipped files and a
# few broken ones.
gatsbi_fuzzer(config_fuzz
  SOURCES config_fuzz.cpp
  LIBS gatsbi_config
  CORPUS ${PROJECT_SOURCE_DIR}/config ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
