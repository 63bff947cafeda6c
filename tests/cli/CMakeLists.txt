file(GLOB EMFF_CLI_TESTS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.py")
# emff-mpi, when MPI was found: the ensemble tests run it under mpirun -n 2.
set(EMFF_MPI_EXE "")
if(TARGET emff_mpi)
  set(EMFF_MPI_EXE "$<TARGET_FILE:emff_mpi>")
endif()
# Seconds each file took in the release suite (a fresh clone has no ctest cost data): the longest start first, so
# that two jobs finish together instead of the slowest file running alone at the end.
set(EMFF_CLI_COST_test_reliability 73)
set(EMFF_CLI_COST_test_reproduce 52)
set(EMFF_CLI_COST_test_readme 20)
set(EMFF_CLI_COST_test_simulate_formation 18)
set(EMFF_CLI_COST_test_ensembles 15)
foreach(test_file IN LISTS EMFF_CLI_TESTS)
  get_filename_component(test_name ${test_file} NAME_WE)
  add_test(NAME cli.${test_name}
           COMMAND ${EMFF_PYTHON} -m pytest -q -p no:cacheprovider ${test_file})
  set_tests_properties(cli.${test_name} PROPERTIES
    ENVIRONMENT "EMFF_EXE=$<TARGET_FILE:emff_cli>;EMFF_MPI_EXE=${EMFF_MPI_EXE};EMFF_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    TIMEOUT 600)
  if(DEFINED EMFF_CLI_COST_${test_name})
    set_tests_properties(cli.${test_name} PROPERTIES COST ${EMFF_CLI_COST_${test_name}})
  endif()
endforeach()
