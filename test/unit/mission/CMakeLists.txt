gatsbi_test(mission_test SOURCES mission_test.cpp LIBS gatsbi_mission)
