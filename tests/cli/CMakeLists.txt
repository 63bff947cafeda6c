file(GLOB EMFF_CLI_TESTS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.py")
# emff-mpi, when MPI was found: the ensemble tests run it under mpirun -n 2.
set(EMFF_MPI_EXE "")
if(TARGET emff_mpi)
  set(EMFF_MPI_EXE "$<TARGET_FILE:emff_mpi>")
endif()
# Seconds each file took in the release suite on 2 cores (docs/performance.md): the test's COST (a fresh clone has no
# ctest cost data: the longest start first, so that two jobs finish together instead of the slowest file running
# alone at the end) and its timeout, five times that (at least 60 s) times EMFF_TEST_TIME_SCALE.
set(EMFF_CLI_SECONDS_test_reliability_renders 78)
set(EMFF_CLI_SECONDS_test_reliability 9)
set(EMFF_CLI_SECONDS_test_reproduce 67)
set(EMFF_CLI_SECONDS_test_readme 17)
set(EMFF_CLI_SECONDS_test_simulate_formation 18)
set(EMFF_CLI_SECONDS_test_ensembles 17)
set(EMFF_CLI_SECONDS_test_shards 6)
set(EMFF_CLI_SECONDS_test_formation_control_runs 32)
set(EMFF_CLI_SECONDS_test_reliability_folders 11)
set(EMFF_CLI_SECONDS_test_formation_control 1)
set(EMFF_CLI_SECONDS_test_simulate 2)
set(EMFF_CLI_SECONDS_test_analyze 1)
set(EMFF_CLI_SECONDS_test_design 1)
set(EMFF_CLI_SECONDS_test_actuators 10)
set(EMFF_CLI_SECONDS_test_both_kinds 32)
# Left out under the sanitizers (label `long`): they repeat the report pipeline or the formation closed loops at full
# length; their C++ runs there in shorter tests.
set(EMFF_LONG_CLI_TESTS cli.test_reproduce cli.test_readme cli.test_simulate_formation cli.test_ensembles
                        cli.test_reliability_renders cli.test_reliability_folders cli.test_formation_control_runs
                        cli.test_both_kinds)
set(EMFF_LONG_CLI_TESTS ${EMFF_LONG_CLI_TESTS} PARENT_SCOPE)
# Those that draw a report with matplotlib (label `render`).
set(EMFF_RENDER_CLI_TESTS cli.test_reproduce cli.test_reliability_renders cli.test_formation_control_runs)
# test_reliability is the longest file (about five minutes under the sanitizers): its tests that render a report run
# as a test of their own, so that the two halves (about 160 s and 120 s there) share the two jobs.
set(EMFF_RELIABILITY_REPORTS "render")
# Its tests that run the whole reproduction two or three times to check the report folder's replacement (about 85 s
# of the file's 100 s under the sanitizers) run as a third test, which the sanitize preset leaves out: the folder's
# C++ (io::ReportFolder) runs under the sanitizers in tests/io/report_folder_test.cpp, and the file's other tests run
# the CLI's output paths there.
set(EMFF_RELIABILITY_FOLDERS "replaced_whole or interrupted_reproduce or empty_folder_may or symlink_to_report")
# test_formation_control's closed-loop runs and SciPy searches (about 13 s here, 190 s under the sanitizers) run as a
# test of their own, which the sanitize preset leaves out; its parsing and refusal tests run in both suites.
set(EMFF_FORMATION_RUNS "converge or least_norm or spectrum or sec_v or agrees_with_the_paper or report_of_the_pair")
foreach(test_file IN LISTS EMFF_CLI_TESTS)
  get_filename_component(test_name ${test_file} NAME_WE)
  set(parts ${test_name})
  if(test_name STREQUAL "test_reliability")
    set(parts test_reliability test_reliability_renders test_reliability_folders)
  elseif(test_name STREQUAL "test_formation_control")
    set(parts test_formation_control test_formation_control_runs)
  endif()
  foreach(part IN LISTS parts)
    set(selection "")
    if(part STREQUAL "test_reliability")
      set(selection -k "not (${EMFF_RELIABILITY_REPORTS} or ${EMFF_RELIABILITY_FOLDERS})")
    elseif(part STREQUAL "test_reliability_renders")
      set(selection -k "${EMFF_RELIABILITY_REPORTS}")
    elseif(part STREQUAL "test_reliability_folders")
      set(selection -k "(${EMFF_RELIABILITY_FOLDERS}) and not (${EMFF_RELIABILITY_REPORTS})")
    elseif(part STREQUAL "test_formation_control")
      set(selection -k "not (${EMFF_FORMATION_RUNS})")
    elseif(part STREQUAL "test_formation_control_runs")
      set(selection -k "${EMFF_FORMATION_RUNS}")
    endif()
    if(NOT DEFINED EMFF_CLI_SECONDS_${part})
      message(FATAL_ERROR "tests/cli/${test_name}.py: give its measured time as EMFF_CLI_SECONDS_${part} above")
    endif()
    add_test(NAME cli.${part}
             COMMAND ${EMFF_PYTHON} -m pytest -q -p no:cacheprovider ${test_file} ${selection})
    set_tests_properties(cli.${part} PROPERTIES
      ENVIRONMENT "EMFF_EXE=$<TARGET_FILE:emff_cli>;EMFF_MPI_EXE=${EMFF_MPI_EXE};EMFF_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
      COST ${EMFF_CLI_SECONDS_${part}})
    math(EXPR timeout "5 * ${EMFF_CLI_SECONDS_${part}}")
    if(timeout LESS 60)
      set(timeout 60)
    endif()
    math(EXPR timeout "${timeout} * ${EMFF_TEST_TIME_SCALE}")
    set(labels integration)
    if(cli.${part} IN_LIST EMFF_LONG_CLI_TESTS)
      list(APPEND labels long)
    endif()
    if(cli.${part} IN_LIST EMFF_RENDER_CLI_TESTS)
      list(APPEND labels render)
    endif()
    set_tests_properties(cli.${part} PROPERTIES TIMEOUT ${timeout} LABELS "${labels}")
  endforeach()
endforeach()
