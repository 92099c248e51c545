add_library(gatsbi_exec STATIC scheduler.cpp arena.cpp errors.cpp)
target_link_libraries(gatsbi_exec PUBLIC Threads::Threads)

# OBJECT libraries so that the replacement operators are always linked in.
# Exactly one of these provides the global operator new of a binary (see alloc_hooks.hpp).
add_library(gatsbi_global_arena OBJECT global_arena.cpp)
target_link_libraries(gatsbi_global_arena PUBLIC gatsbi_exec)
add_library(gatsbi_alloc_counter OBJECT alloc_counter.cpp)
target_link_libraries(gatsbi_alloc_counter PUBLIC gatsbi_exec)
