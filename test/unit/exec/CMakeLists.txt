gatsbi_test(exec_scheduler_test SOURCES scheduler_test.cpp LIBS gatsbi_exec gatsbi_sim)
gatsbi_test(exec_arena_test SOURCES arena_test.cpp LIBS gatsbi_exec gatsbi_alloc_counter)
gatsbi_test(exec_errors_test SOURCES errors_test.cpp LIBS gatsbi_exec)
