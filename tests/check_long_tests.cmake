# Run by the test ctest.long_tests_are_real_tests: every name tests/long_tests.cmake and tests/cli/CMakeLists.txt
# label `long` must be a test, or a renamed test would silently lose its label (set_tests_properties in a CTest
# include file ignores unknown names) and the sanitize suite would run it. Arguments: -DCTEST=... -DBUILD=...
# -DEXPECTED=<the number of names>.
execute_process(COMMAND ${CTEST} -N -L "^long$" WORKING_DIRECTORY ${BUILD} OUTPUT_VARIABLE listing RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "ctest -N -L long failed (${rc}):\n${listing}")
endif()
string(REGEX MATCH "Total Tests: ([0-9]+)" total "${listing}")
if(NOT CMAKE_MATCH_1 EQUAL EXPECTED)
  message(FATAL_ERROR "${EXPECTED} names are labelled long, but ctest finds ${CMAKE_MATCH_1} tests with that label: "
                      "a listed test was renamed or removed (tests/long_tests.cmake, tests/cli/CMakeLists.txt).\n"
                      "${listing}")
endif()
message(STATUS "all ${EXPECTED} tests labelled long exist")
