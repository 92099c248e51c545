# SITL baselines: oracle and SIP-style routes on small worlds.
if(TARGET gatsbi_sitl_baselines)
  gatsbi_test(sitl_baselines_tests SOURCES baselines_test.cpp LIBS gatsbi_sitl_baselines)
endif()
