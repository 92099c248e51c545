# The serial-loopback bench (CONVENTIONS §12): socat pty pair, a scripted PX4 on node-mavlink
# (peer.mjs, pinned by package-lock.json; toolchain/bootstrap runs `npm ci` here), and the real
# gatsbi binary — the flight preset's build/flight/firmware/gatsbi when it exists and accepts
# bench.toml, else this build's. About 40 s.
find_program(GATSBI_NODE node)
if(NOT GATSBI_NODE)
  # Not skipped: a missing peer is a failing test that says what to do.
  message(WARNING "node not found: the MAVLink bench test will fail (run ./toolchain/bootstrap)")
  add_test(NAME mavlink_bench COMMAND sh -c "echo 'node not found: run ./toolchain/bootstrap'; exit 1")
  return()
endif()
set(_bench_args
  --host-gatsbi $<TARGET_FILE:gatsbi>
  --flight-gatsbi ${PROJECT_SOURCE_DIR}/build/flight/firmware/gatsbi
  --out ${CMAKE_CURRENT_BINARY_DIR}/run)
if(TARGET gatsbi-log)
  list(APPEND _bench_args --gatsbi-log $<TARGET_FILE:gatsbi-log>)
endif()
add_test(NAME mavlink_bench COMMAND ${GATSBI_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/run_bench.mjs ${_bench_args}
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
# It owns a pty pair and real time: never beside another timing-sensitive test.
set_tests_properties(mavlink_bench PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE)

# The bench configuration itself is valid.
add_test(NAME mavlink_bench_config COMMAND $<TARGET_FILE:gatsbi> --check-config ${CMAKE_CURRENT_SOURCE_DIR}/bench.toml)
