# pybind11 module over the library (built against Debian's /usr/bin/python3, which has numpy and scipy).
set(Python_EXECUTABLE ${EMFF_PYTHON})
find_package(Python COMPONENTS Interpreter Development REQUIRED)
find_package(pybind11 CONFIG REQUIRED)
pybind11_add_module(emff_py emff_py.cpp)
target_link_libraries(emff_py PRIVATE emff::emff emff_warnings)
set_target_properties(emff_py PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)

if(EMFF_BUILD_TESTS)
  add_test(NAME python.reference_model
           COMMAND ${EMFF_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python.reference_model PROPERTIES
    ENVIRONMENT "EMFF_EXE=$<TARGET_FILE:emff_cli>;EMFF_PYTHON_MODULE_DIR=${PROJECT_BINARY_DIR}/python" TIMEOUT 300
    COST 65)  # seconds in the release suite: started first (tests/cli/CMakeLists.txt)
endif()
