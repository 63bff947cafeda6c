# The Python package `emff` (python/emff: pure Python over the pybind11 module emff._core, built from bindings/) for
# Debian's /usr/bin/python3, which has numpy and scipy. In the build tree it is assembled in <build>/python/emff, so
# that PYTHONPATH=<build>/python imports it; `cmake --install` puts it under <prefix>/lib/python3/dist-packages, the
# layout of Debian's python3 (docs/python.md).
set(Python_EXECUTABLE ${EMFF_PYTHON})
find_package(Python COMPONENTS Interpreter Development REQUIRED)
find_package(pybind11 CONFIG REQUIRED)

file(GLOB EMFF_BINDING_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/bindings/*.cpp")
# NO_EXTRAS: no link-time optimization (the work is in libemff, which is not LTO-compiled; LTO only lengthened the
# link, serially); the symbols are still stripped in release builds.
pybind11_add_module(emff_python_core NO_EXTRAS ${EMFF_BINDING_SOURCES})
if(CMAKE_BUILD_TYPE MATCHES "^(Release|MinSizeRel)$")
  pybind11_strip(emff_python_core)
endif()
target_link_libraries(emff_python_core PRIVATE emff::emff emff_warnings)
set_target_properties(emff_python_core PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)  # pybind11 parsed twice, not seven times
set(EMFF_PYTHON_PACKAGE_DIR ${PROJECT_BINARY_DIR}/python/emff)
set_target_properties(emff_python_core PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${EMFF_PYTHON_PACKAGE_DIR})

file(GLOB EMFF_PYTHON_PACKAGE_FILES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/emff/*.py"
     "${CMAKE_CURRENT_SOURCE_DIR}/emff/*.pyi" "${CMAKE_CURRENT_SOURCE_DIR}/emff/py.typed")
set(EMFF_PYTHON_STAMP ${EMFF_PYTHON_PACKAGE_DIR}/package.stamp)
add_custom_command(OUTPUT ${EMFF_PYTHON_STAMP}
                   COMMAND ${CMAKE_COMMAND} -E make_directory ${EMFF_PYTHON_PACKAGE_DIR}
                   COMMAND ${CMAKE_COMMAND} -E copy ${EMFF_PYTHON_PACKAGE_FILES} ${EMFF_PYTHON_PACKAGE_DIR}
                   COMMAND ${CMAKE_COMMAND} -E touch ${EMFF_PYTHON_STAMP}
                   DEPENDS ${EMFF_PYTHON_PACKAGE_FILES}
                   COMMENT "Assembling the Python package emff")
add_custom_target(emff_python_package ALL DEPENDS ${EMFF_PYTHON_STAMP})
add_dependencies(emff_python_core emff_python_package)

set(EMFF_PYTHON_INSTALL_DIR lib/python3/dist-packages/emff)
install(TARGETS emff_python_core LIBRARY DESTINATION ${EMFF_PYTHON_INSTALL_DIR})
install(FILES ${EMFF_PYTHON_PACKAGE_FILES} DESTINATION ${EMFF_PYTHON_INSTALL_DIR})

if(EMFF_BUILD_TESTS)
  add_test(NAME python.reference_model
           COMMAND ${EMFF_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests
                   --ignore=${CMAKE_CURRENT_SOURCE_DIR}/tests/test_module.py
                   --ignore=${CMAKE_CURRENT_SOURCE_DIR}/tests/test_formation_module.py)
  # The module against SciPy and the CLI, imported from the build tree as PYTHONPATH=<build>/python.
  add_test(NAME python.module
           COMMAND ${EMFF_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_module.py
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_formation_module.py)
  set_tests_properties(python.reference_model python.module PROPERTIES
    ENVIRONMENT "EMFF_EXE=$<TARGET_FILE:emff_cli>;PYTHONPATH=${PROJECT_BINARY_DIR}/python")
  # Timeouts about five times the measured 58 s and 5 s (docs/performance.md).
  math(EXPR EMFF_REFERENCE_TIMEOUT "300 * ${EMFF_TEST_TIME_SCALE}")
  math(EXPR EMFF_MODULE_TIMEOUT "60 * ${EMFF_TEST_TIME_SCALE}")
  set_tests_properties(python.reference_model PROPERTIES TIMEOUT ${EMFF_REFERENCE_TIMEOUT} LABELS "integration;render")
  set_tests_properties(python.module PROPERTIES TIMEOUT ${EMFF_MODULE_TIMEOUT} LABELS integration)
  set_tests_properties(python.reference_model PROPERTIES COST 65)  # seconds: started first (tests/cli/CMakeLists.txt)
endif()
