# Writes version.cpp from version.cpp.in with the source tree's `git describe`; run at every build
# (the gatsbi_version target, `cmake -P`), not only at configure time, so a build made after a commit
# or an edit reports that commit (and -dirty). configure_file rewrites the file only when its text
# changes, so a build with nothing new recompiles nothing. Outside a git checkout: "unknown".
# In: SOURCE_DIR, INPUT, OUTPUT, PROJECT_VERSION, CMAKE_BUILD_TYPE, GATSBI_TARGET_NAME, GATSBI_STATIC_BOOL.
execute_process(COMMAND git describe --always --dirty --tags WORKING_DIRECTORY ${SOURCE_DIR}
                OUTPUT_VARIABLE GATSBI_GIT_DESCRIBE OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT GATSBI_GIT_DESCRIBE)
  set(GATSBI_GIT_DESCRIBE "unknown")
endif()
configure_file(${INPUT} ${OUTPUT} @ONLY)
