# emff installed into a temporary prefix and used from there (tests/install/test_installed_tree.py): the C++ example
# with find_package(emff) and with pkg-config, the Python examples, the installed CLI and its renderer.
add_test(NAME install.examples COMMAND ${EMFF_PYTHON} -m pytest -q -p no:cacheprovider
                                       ${CMAKE_CURRENT_SOURCE_DIR}/test_installed_tree.py)
set_tests_properties(install.examples PROPERTIES
  ENVIRONMENT "EMFF_BUILD_DIR=${PROJECT_BINARY_DIR};EMFF_SOURCE_DIR=${PROJECT_SOURCE_DIR};EMFF_CXX=${CMAKE_CXX_COMPILER}"
  TIMEOUT 330 COST 66 RUN_SERIAL FALSE LABELS integration)  # measured 66 s
