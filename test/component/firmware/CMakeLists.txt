gatsbi_test(firmware_cli_test SOURCES cli_test.cpp signal_test.cpp LIBS gatsbi_log)
add_dependencies(firmware_cli_test gatsbi)
target_compile_definitions(firmware_cli_test PRIVATE GATSBI_EXE="$<TARGET_FILE:gatsbi>")

# The flight and aarch64 presets' binaries (built by toolchain/check before ctest runs).
add_test(NAME firmware_static_flight
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_static.sh ${PROJECT_SOURCE_DIR}/build/flight/firmware/gatsbi)
add_test(NAME firmware_static_aarch64
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_static.sh ${PROJECT_SOURCE_DIR}/build/aarch64/firmware/gatsbi
                 qemu-aarch64-static)
set_tests_properties(firmware_static_flight firmware_static_aarch64 PROPERTIES PASS_REGULAR_EXPRESSION "PASS")

gatsbi_test(firmware_mount_test SOURCES mount_test.cpp LIBS gatsbi_firmware gatsbi_global_arena)
