# SITL runner: the leftovers classifier (why an inspectable voxel was left uninspected).
if(TARGET gatsbi_sitl_leftovers)
  gatsbi_test(sitl_leftovers_tests SOURCES leftovers_test.cpp LIBS gatsbi_sitl_leftovers)
endif()
