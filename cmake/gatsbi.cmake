# Small helpers shared by every folder.

# gatsbi_test(NAME SOURCES... [LIBS libs...]): one GoogleTest binary registered with ctest.
# Tests run from the source root so that ../shared/data resolves; GATSBI_SHARED_DIR says where it is.
set(GATSBI_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "The shared/ folder beside the project")
function(gatsbi_test name)
  if(NOT GATSBI_TESTS)
    return()
  endif()
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main Threads::Threads)
  target_compile_definitions(${name} PRIVATE
    GATSBI_SHARED_DIR="${GATSBI_SHARED_DIR}" GATSBI_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    GATSBI_BINARY_DIR="${PROJECT_BINARY_DIR}")
  add_test(NAME ${name} COMMAND ${name} --gtest_brief=1 WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endfunction()

# gatsbi_fuzzer(NAME SOURCES... LIBS... CORPUS dir...): a libFuzzer harness (fuzz preset), and
# always a regression runner that replays the seed corpus through the same entry point.
function(gatsbi_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS;CORPUS" ${ARGN})
  if(GATSBI_FUZZ)
    add_executable(${name} ${F_SOURCES})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(${name} PRIVATE ${F_LIBS})
    if(NOT TARGET gatsbi_fuzzers)
      add_custom_target(gatsbi_fuzzers)  # every harness, for `cmake --build --target gatsbi_fuzzers`
    endif()
    add_dependencies(gatsbi_fuzzers ${name})
    # toolchain/fuzz reads the seed folders from here.
    string(REPLACE ";" "\n" _seeds "${F_CORPUS}")
    file(WRITE ${PROJECT_BINARY_DIR}/fuzzers/${name}.corpus "${_seeds}\n")
  elseif(GATSBI_TESTS)
    add_executable(${name}_replay ${F_SOURCES} ${PROJECT_SOURCE_DIR}/test/fuzz/replay_main.cpp)
    target_link_libraries(${name}_replay PRIVATE ${F_LIBS})
    add_test(NAME ${name}_replay COMMAND ${name}_replay ${F_CORPUS} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  endif()
endfunction()

# gatsbi_add_subdirs(): adds every child folder that has a CMakeLists.txt, so that each
# subsystem registers itself without editing its parent (target references resolve late).
macro(gatsbi_add_subdirs)
  file(GLOB _gatsbi_children LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
  list(SORT _gatsbi_children)
  foreach(_c ${_gatsbi_children})
    if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${_c} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_c}/CMakeLists.txt)
      add_subdirectory(${_c})
    endif()
  endforeach()
endmacro()
