cmake_minimum_required(VERSION 3.25)
project(emff VERSION 0.1.0 DESCRIPTION "Electromagnetic formation flight dynamics and control" LANGUAGES C CXX Fortran)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

option(EMFF_BUILD_TESTS "Build the GoogleTest suite" ON)
option(EMFF_BUILD_BENCHMARKS "Build the Google Benchmark cases" ON)
option(EMFF_BUILD_PYTHON "Build the pybind11 module (python/)" ON)
option(EMFF_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" ON)
option(EMFF_BUILD_MPI "Build emff-mpi, the ensembles across MPI ranks (needs an MPI library, e.g. OpenMPI)" ON)
option(EMFF_BUILD_FUZZERS "Build the libFuzzer targets (fuzz/; clang only, the sanitize preset)" OFF)
# The sanitize preset compiles the library at -O1 and the thin targets around it at -O0: they take half the time to
# compile under the sanitizers, and the work they run is the library's.
set(EMFF_FRONTEND_COMPILE_OPTIONS "" CACHE STRING "Extra compile options of the tests, the CLI and the fuzzers")

# Dependencies: Debian packages only (scripts/setup installs them).
# Every emff process used to spend most of its start-up in the dynamic loader: 13 shared libraries, OpenSSL's
# libcrypto (for one SHA-256) alone about 0.7 ms of its 3 ms. Debian ships position-independent static archives of
# libcrypto, SUNDIALS, LAPACK and BLAS, so the build links those statically: what emff uses of them is copied in,
# and nothing of them is looked up at start-up (docs/performance.md). The Fortran runtime stays shared: GCC's
# libgfortran.a uses a thread-local model that a shared object (the Python module) cannot hold.
option(EMFF_STATIC_DEPENDENCIES "Link libcrypto, SUNDIALS, LAPACK and BLAS statically" ON)
if(EMFF_STATIC_DEPENDENCIES)
  set(OPENSSL_USE_STATIC_LIBS TRUE)
  set(BLA_STATIC ON)
  set(EMFF_SUNDIALS_VARIANT static)
else()
  set(EMFF_SUNDIALS_VARIANT shared)
endif()
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS REQUIRED)
find_package(LAPACK REQUIRED)
find_package(SLICOT REQUIRED)
find_package(fmt REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)  # SHA-256 of scenario files in reports
find_path(VALIJSON_INCLUDE_DIR valijson/validator.hpp REQUIRED)  # JSON Schema validation (libvalijson-dev)

# Debian's interpreter carries python3-numpy/scipy/matplotlib; the python3 first on PATH may not.
find_program(EMFF_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT EMFF_PYTHON)
  find_program(EMFF_PYTHON NAMES python3 REQUIRED)
endif()

add_library(emff_warnings INTERFACE)
target_compile_options(emff_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(EMFF_WARNINGS_AS_ERRORS)
  target_compile_options(emff_warnings INTERFACE -Werror)
endif()

include(GNUInstallDirs)

# One library; each package (physics, model, linear, control, sim, sizing, io) is a folder of src/.
file(GLOB_RECURSE EMFF_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
add_library(emff ${EMFF_SOURCES})
add_library(emff::emff ALIAS emff)
# Unity build: the library's files share Eigen, AutoDiff and the model headers, which a batch parses and instantiates
# once (about half the compile time). Files whose internal types would leak across a batch are compiled alone.
set_target_properties(emff PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
set_source_files_properties(src/sim/cvode_integrator.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
set_target_properties(emff PROPERTIES POSITION_INDEPENDENT_CODE ON)  # linked into the Python module too
target_include_directories(emff PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(emff SYSTEM PRIVATE ${VALIJSON_INCLUDE_DIR})
target_link_libraries(emff
  PUBLIC Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json
  PRIVATE $<BUILD_INTERFACE:emff_warnings> SLICOT::SLICOT tomlplusplus::tomlplusplus OpenSSL::Crypto
          SUNDIALS::cvode_${EMFF_SUNDIALS_VARIANT} SUNDIALS::nvecserial_${EMFF_SUNDIALS_VARIANT}
          SUNDIALS::sunmatrixdense_${EMFF_SUNDIALS_VARIANT} SUNDIALS::sunlinsoldense_${EMFF_SUNDIALS_VARIANT})
target_compile_definitions(emff PUBLIC EIGEN_MPL2_ONLY)
configure_file(cmake/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/include/emff/version.hpp @ONLY)
# The paper's scenario file is the single source of the defaults: embed it (re-run on change).
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/paper.toml)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/paper.toml EMFF_PAPER_SCENARIO_TEXT)
configure_file(cmake/embedded_scenario.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/include/emff/io/embedded_scenario.hpp @ONLY)
# summary.json's JSON Schema is shared with the renderer: embed it too, so emff validates what it writes (valijson).
set(EMFF_SUMMARY_SCHEMA ${CMAKE_CURRENT_SOURCE_DIR}/python/emff_report/summary.schema.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${EMFF_SUMMARY_SCHEMA})
file(READ ${EMFF_SUMMARY_SCHEMA} EMFF_SUMMARY_SCHEMA_TEXT)
configure_file(cmake/summary_schema.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/include/emff/reproduction/summary_schema.hpp
               @ONLY)

add_subdirectory(apps/emff)
include(cmake/install.cmake)  # the library, headers, emffConfig.cmake and emff.pc (docs/install.md)

if(EMFF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(EMFF_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(EMFF_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(EMFF_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
