# gatsbi_config: the parameter schema, the parameter and schedule loaders, the docs renderer.
# Platform-free: texts in, typed values and problems out. toml++ stays private to the .cpp files.
add_library(gatsbi_config STATIC
  params.cpp
  config.cpp
  schedule.cpp
  doc.cpp
  text.cpp
  toml_check.cpp)
target_include_directories(gatsbi_config PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gatsbi_config PRIVATE gatsbi_tomlpp)
# gatsbi_fuzzer() instruments only the harness; the parser under test must carry coverage
# (and the sanitizers) too, or libFuzzer fuzzes blind.
if(GATSBI_FUZZ)
  target_compile_options(gatsbi_config PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
endif()
