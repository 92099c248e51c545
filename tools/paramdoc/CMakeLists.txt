# gatsbi-paramdoc prints docs/parameters.md from the schema; the check keeps the committed file
# equal to it (test/unit/config checks the same from inside the unit tests).
add_executable(gatsbi-paramdoc main.cpp)
target_link_libraries(gatsbi-paramdoc PRIVATE gatsbi_config)
set_target_properties(gatsbi-paramdoc PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)
if(GATSBI_TESTS)
  add_test(NAME paramdoc_up_to_date
           COMMAND gatsbi-paramdoc --check ${PROJECT_SOURCE_DIR}/docs/parameters.md
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endif()
