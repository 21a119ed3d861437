# cmake -D TEST_EXECUTABLE=... -D TEST_PREFIX=... -D SKIP_FILE=... -D WORKING_DIRECTORY=...
#       -D ENVIRONMENT=NAME=VALUE -D OUTPUT=... -P suite_tests.cmake
#
# The sanitized build's test discovery (CMakeLists.txt): one ctest per GoogleTest
# suite instead of one per test. A sanitized process takes about 0.3 s to start
# (the Release one 0.07 s), so 450 processes were a third of the sanitized suite's
# time. The tests that SKIP_FILE (tests/harden_skip.txt: one regular expression per
# line, matched against "Suite.Test" as ctest's -E would) names are left out of
# their suite's filter; a suite left with none is not registered.
# Run after each link of TEST_EXECUTABLE; writes OUTPUT, which ctest includes.

set(skip_patterns "")
file(STRINGS "${SKIP_FILE}" skip_lines)
foreach(line IN LISTS skip_lines)
  if(NOT line MATCHES "^[ \t]*(#|$)")
    string(STRIP "${line}" line)
    list(APPEND skip_patterns "${line}")
  endif()
endforeach()

execute_process(COMMAND "${TEST_EXECUTABLE}" --gtest_list_tests
                OUTPUT_VARIABLE listing RESULT_VARIABLE status TIMEOUT 60)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "${TEST_EXECUTABLE} --gtest_list_tests failed (${status}):\n${listing}")
endif()

# The listing: "Suite." lines, each followed by its "  Test" lines; a parameterised
# suite or test carries a "  # GetParam() = ..." comment, dropped here.
string(REPLACE ";" "\\;" listing "${listing}")
string(REPLACE "\n" ";" listing "${listing}")
set(suites "")
set(suite "")
foreach(line IN LISTS listing)
  string(REGEX REPLACE "[ ]+#.*$" "" line "${line}")
  if(line MATCHES "^([^ ].*)\\.$")
    set(suite "${CMAKE_MATCH_1}")
    list(APPEND suites "${suite}")
    set("kept_${suite}" "")
    set("dropped_${suite}" 0)
  elseif(line MATCHES "^  (.+)$")
    set(name "${suite}.${CMAKE_MATCH_1}")
    set(skipped FALSE)
    foreach(pattern IN LISTS skip_patterns)
      if(name MATCHES "${pattern}")
        set(skipped TRUE)
        break()
      endif()
    endforeach()
    if(skipped)
      math(EXPR "dropped_${suite}" "${dropped_${suite}} + 1")
    else()
      list(APPEND "kept_${suite}" "${name}")
    endif()
  endif()
endforeach()

set(script "# Written by cmake/suite_tests.cmake from ${TEST_EXECUTABLE} --gtest_list_tests\n")
foreach(suite IN LISTS suites)
  if(NOT kept_${suite})
    continue()
  endif()
  if(dropped_${suite} EQUAL 0)
    set(filter "${suite}.*")
  else()
    list(JOIN "kept_${suite}" ":" filter)
  endif()
  string(APPEND script "add_test([==[${TEST_PREFIX}${suite}]==] [==[${TEST_EXECUTABLE}]==] [==[--gtest_filter=${filter}]==])\n"
                       "set_tests_properties([==[${TEST_PREFIX}${suite}]==] PROPERTIES WORKING_DIRECTORY [==[${WORKING_DIRECTORY}]==]\n"
                       "                     ENVIRONMENT [==[${ENVIRONMENT}]==])\n")
endforeach()
file(WRITE "${OUTPUT}.tmp" "${script}")
file(RENAME "${OUTPUT}.tmp" "${OUTPUT}")
