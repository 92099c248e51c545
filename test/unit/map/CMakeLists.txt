gatsbi_test(map_unit_test
  SOURCES semantic_map_test.cpp octomap_equivalence_test.cpp soak_test.cpp
  LIBS gatsbi_map)
# The same soak inside a real arena (the flight allocator): the map must stay in its share and
# degrade, not crash, when the arena itself runs dry.
gatsbi_test(map_arena_test SOURCES arena_soak_test.cpp LIBS gatsbi_map gatsbi_global_arena)
