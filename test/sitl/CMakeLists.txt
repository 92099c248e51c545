# gatsbi-sitl end to end (tools/sitl/runner): a full waypoint lap of the default scene, an inspection
# of a small block by the GATSBI loop and by the oracle (checked from the run folder), two runs with
# the same seed giving the same log_sha256, malformed scene files refused with exit 2, and a block
# standing below z = 0 inspected there too; the LiDAR revolution stride (packets 3:1 at 1 and 3); the
# same flight with the LiDAR's clock wrapping at the top of the hour 10 s in.
foreach(case lap inspect oracle determinism refused sunken stride hour)
  add_test(NAME sitl_runner_${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sitl_runner_test.sh $<TARGET_FILE:gatsbi-sitl> ${case}
                   ${CMAKE_CURRENT_BINARY_DIR}/work_${case} ${PROJECT_SOURCE_DIR}/config)
  set_tests_properties(sitl_runner_${case} PROPERTIES PASS_REGULAR_EXPRESSION "PASS" FAIL_REGULAR_EXPRESSION "FAIL" TIMEOUT 120)
endforeach()
# The paper's equal-time / equal-distance comparison of two run folders (tools/sitl/compare_runs.py).
add_test(NAME sitl_compare_runs
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/compare_runs_test.sh ${PROJECT_SOURCE_DIR}/tools/sitl/compare_runs.py
                 ${CMAKE_CURRENT_BINARY_DIR}/work_compare)
set_tests_properties(sitl_compare_runs PROPERTIES PASS_REGULAR_EXPRESSION "PASS" FAIL_REGULAR_EXPRESSION "FAIL" TIMEOUT 60)
# A setting over planner seeds against the oracle (tools/sitl/seed_sweep.py) on the small block.
add_test(NAME sitl_seed_sweep
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/seed_sweep_test.sh $<TARGET_FILE:gatsbi-sitl> ${PROJECT_SOURCE_DIR}/tools/sitl/seed_sweep.py
                 ${PROJECT_SOURCE_DIR}/tools/sitl/compare_runs.py ${CMAKE_CURRENT_BINARY_DIR}/work_seed_sweep ${PROJECT_SOURCE_DIR}/config)
set_tests_properties(sitl_seed_sweep PROPERTIES PASS_REGULAR_EXPRESSION "PASS bad arguments" FAIL_REGULAR_EXPRESSION "FAIL" TIMEOUT 480)
