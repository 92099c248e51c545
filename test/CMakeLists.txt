if(GATSBI_TESTS)
  gatsbi_add_subdirs()
else()
  add_subdirectory(fuzz)  # fuzz preset: harnesses only
endif()
