# gatsbi_gtsp: GTSP instance, GTSP-LIB reader, anytime solvers (partition and covering).
# Platform-free: no files, no clocks; time comes in through exec::Budget.
add_library(gatsbi_gtsp STATIC instance.cpp gtsplib.cpp solver.cpp cover_solver.cpp)
target_include_directories(gatsbi_gtsp PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gatsbi_gtsp PUBLIC gatsbi_exec)
