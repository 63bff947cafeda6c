find_package(GTest REQUIRED)
include(GoogleTest)

# Every tests/<package>/*_test.cpp joins one test binary; gtest_discover_tests makes each case a ctest test.
file(GLOB_RECURSE EMFF_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp")
list(FILTER EMFF_TEST_SOURCES EXCLUDE REGEX "/cli/")
add_executable(emff_tests ${EMFF_TEST_SOURCES})
target_include_directories(emff_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(emff_tests PRIVATE emff::emff emff_warnings GTest::gtest GTest::gtest_main)
target_compile_definitions(emff_tests PRIVATE EMFF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(emff_tests PRIVATE ${EMFF_FRONTEND_COMPILE_OPTIONS})
# Unity build: the test files share heavy headers (gtest, Eigen's decompositions, the oracles in support/), which
# one translation unit per batch parses and instantiates once.
set_target_properties(emff_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 6)
# Labels: `unit` (every GoogleTest case), `long` (also: the cases tests/long_tests.cmake lists, left out under the
# sanitizers), `integration` (the CLI, the Python module and the installed tree, run as a user would) and `render`
# (those that draw a report with matplotlib). `ctest -L unit -LE long` is the quick loop while editing.
# Timeouts are about five times the longest measured time of each group in the release build (docs/performance.md),
# times EMFF_TEST_TIME_SCALE: 1 for the release build, more where every test runs slower (the sanitize preset).
set(EMFF_TEST_TIME_SCALE 1 CACHE STRING "Factor on every test's timeout (the sanitize preset's tests run 10-50x slower)")
math(EXPR EMFF_UNIT_TIMEOUT "30 * ${EMFF_TEST_TIME_SCALE}")  # the longest case: about 1 s
math(EXPR EMFF_LONG_UNIT_TIMEOUT "60 * ${EMFF_TEST_TIME_SCALE}")  # the longest: about 9 s
gtest_discover_tests(emff_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${EMFF_UNIT_TIMEOUT} LABELS unit)
configure_file(long_tests.cmake ${CMAKE_CURRENT_BINARY_DIR}/long_tests.cmake @ONLY)
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/long_tests.cmake)

# Command-line tests run the installed-style executable as a user would.
add_subdirectory(cli)
file(STRINGS long_tests.cmake EMFF_LONG_CXX_NAMES REGEX "^  [A-Z][A-Za-z0-9]*\\.[A-Za-z0-9]+$")
list(LENGTH EMFF_LONG_CXX_NAMES EMFF_LONG_CXX_COUNT)
list(LENGTH EMFF_LONG_CLI_TESTS EMFF_LONG_CLI_COUNT)
math(EXPR EMFF_LONG_COUNT "${EMFF_LONG_CXX_COUNT} + ${EMFF_LONG_CLI_COUNT}")
add_test(NAME ctest.long_tests_are_real_tests
         COMMAND ${CMAKE_COMMAND} -DCTEST=${CMAKE_CTEST_COMMAND} -DBUILD=${PROJECT_BINARY_DIR}
                 -DEXPECTED=${EMFF_LONG_COUNT} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_long_tests.cmake)
set_tests_properties(ctest.long_tests_are_real_tests PROPERTIES LABELS unit TIMEOUT 60)
# The installed tree (needs the Python package, which the sanitize preset does not build).
if(EMFF_BUILD_PYTHON)
  add_subdirectory(install)
endif()
