file(GLOB EMFF_APP_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
add_executable(emff_cli ${EMFF_APP_SOURCES})
set_target_properties(emff_cli PROPERTIES OUTPUT_NAME emff RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(emff_cli PRIVATE emff::emff emff_warnings CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt)
target_compile_options(emff_cli PRIVATE ${EMFF_FRONTEND_COMPILE_OPTIONS})
# The report renderer is the Python package python/emff_report, run with Debian's interpreter. emff finds it at run
# time in <bin>/../share/emff/python: the same layout in the build tree (copied there below) and in an install.
target_compile_definitions(emff_cli PRIVATE EMFF_PYTHON_EXECUTABLE="${EMFF_PYTHON}")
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
add_dependencies(emff_cli emff_report_package)
install(TARGETS emff_cli RUNTIME DESTINATION bin)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/python/emff_report DESTINATION share/emff/python
        PATTERN "__pycache__" EXCLUDE)
