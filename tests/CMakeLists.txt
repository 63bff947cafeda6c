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
gtest_discover_tests(emff_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# Command-line tests run the installed-style executable as a user would.
add_subdirectory(cli)
# The installed tree (needs the Python package, which the sanitize preset does not build).
if(EMFF_BUILD_PYTHON)
  add_subdirectory(install)
endif()
