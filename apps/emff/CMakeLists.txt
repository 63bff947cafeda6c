# The commands are compiled once, into an object library that both executables link: emff (one process; ensembles on
# its threads) and emff-mpi (the same commands; roa, sweep and montecarlo split across the ranks of an MPI job). Only
# process_group_mpi.cpp sees MPI, so emff itself never loads it.
file(GLOB EMFF_APP_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
list(FILTER EMFF_APP_SOURCES EXCLUDE REGEX "process_group_(single|mpi)\\.cpp$")
add_library(emff_cli_commands OBJECT ${EMFF_APP_SOURCES})
target_link_libraries(emff_cli_commands PUBLIC emff::emff CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt
                      PRIVATE emff_warnings)
target_compile_options(emff_cli_commands PRIVATE ${EMFF_FRONTEND_COMPILE_OPTIONS})
# One parse of CLI11 and the library headers. In one translation unit GCC 12 reports a -Wrestrict false positive
# inside std::string (GCC bug 105329); clang, which builds these files under the sanitizers, checks them as well.
set_target_properties(emff_cli_commands PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(emff_cli_commands PRIVATE -Wno-restrict)
endif()
# The report renderer is the Python package python/emff_report, run with Debian's interpreter. emff finds it at run
# time in <bin>/../share/emff/python: the same layout in the build tree (copied there below) and in an install.
target_compile_definitions(emff_cli_commands PRIVATE EMFF_PYTHON_EXECUTABLE="${EMFF_PYTHON}")

add_executable(emff_cli process_group_single.cpp)
set_target_properties(emff_cli PROPERTIES OUTPUT_NAME emff RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(emff_cli PRIVATE emff_cli_commands emff_warnings)
target_compile_options(emff_cli PRIVATE ${EMFF_FRONTEND_COMPILE_OPTIONS})

# Not under the sanitize preset: OpenMPI's own allocations would fill LeakSanitizer's report at every exit.
if(EMFF_BUILD_MPI)
  find_package(MPI COMPONENTS CXX)
endif()
if(EMFF_BUILD_MPI AND MPI_CXX_FOUND)
  add_executable(emff_mpi process_group_mpi.cpp)
  set_target_properties(emff_mpi PROPERTIES OUTPUT_NAME emff-mpi RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  target_link_libraries(emff_mpi PRIVATE emff_cli_commands emff_warnings MPI::MPI_CXX)
  target_compile_options(emff_mpi PRIVATE ${EMFF_FRONTEND_COMPILE_OPTIONS})
  install(TARGETS emff_mpi RUNTIME DESTINATION bin)
elseif(EMFF_BUILD_MPI)
  message(STATUS "MPI not found: emff-mpi is not built (scripts/setup installs libopenmpi-dev)")
endif()
file(GLOB EMFF_REPORT_FILES CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/python/emff_report/*")
set(EMFF_REPORT_STAMP ${PROJECT_BINARY_DIR}/share/emff/python/emff_report.stamp)
add_custom_command(OUTPUT ${EMFF_REPORT_STAMP}
                   COMMAND ${CMAKE_COMMAND} -E rm -rf ${PROJECT_BINARY_DIR}/share/emff/python/emff_report
                   COMMAND ${CMAKE_COMMAND} -E copy_directory ${PROJECT_SOURCE_DIR}/python/emff_report
                           ${PROJECT_BINARY_DIR}/share/emff/python/emff_report
                   COMMAND ${CMAKE_COMMAND} -E touch ${EMFF_REPORT_STAMP}
                   DEPENDS ${EMFF_REPORT_FILES}
                   COMMENT "Copying the report renderer beside the CLI")
add_custom_target(emff_report_package ALL DEPENDS ${EMFF_REPORT_STAMP})
add_dependencies(emff_cli_commands emff_report_package)
install(TARGETS emff_cli RUNTIME DESTINATION bin)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/python/emff_report DESTINATION share/emff/python
        PATTERN "__pycache__" EXCLUDE)
