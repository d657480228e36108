# MPI transport tests (label mpi). Two kinds:
# - programs launched by mpiexec on N ranks (asapp_add_mpi_test): every rank runs the gtest
#   cases, the exit code is combined over ranks (mpi_gtest_main.cc);
# - ordinary gtest programs that run `mpiexec ... asapp solve --transport mpi` and check its
#   outputs against the sim executor / the certified optimum (mpi_solve_test.cc).
# Launcher flags come from the environment (ASAPP_MPI_TEST_ENV) or MPIEXEC_PREFLAGS, never from code:
# as root Open MPI needs OMPI_ALLOW_RUN_AS_ROOT*, on 2 cores the 3- and 5-rank runs need
# oversubscription, and one-host one-sided traffic should use osc sm (docs/DESIGN.md "MPI on one host").
set(ASAPP_MPI_TEST_ENV
  OMPI_ALLOW_RUN_AS_ROOT=1
  OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
  OMPI_MCA_osc=sm
  OMPI_MCA_rmaps_base_oversubscribe=1
  OMP_NUM_THREADS=1
  ASAPP_MPIEXEC=${MPIEXEC_EXECUTABLE}
  "ASAPP_MPIEXEC_PREFLAGS=${MPIEXEC_PREFLAGS}")

add_library(asapp_mpi_gtest_main STATIC mpi_gtest_main.cc)
target_link_libraries(asapp_mpi_gtest_main PUBLIC asapp_testing GTest::gtest)

# asapp_add_mpi_test(<name> NP <ranks> SOURCES <files...> [TIMEOUT <s>])
function(asapp_add_mpi_test name)
  cmake_parse_arguments(T "" "NP;TIMEOUT" "SOURCES" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE asapp_mpi_gtest_main)
  asapp_target_warnings(${name})
  separate_arguments(_pre UNIX_COMMAND "${MPIEXEC_PREFLAGS}")
  separate_arguments(_post UNIX_COMMAND "${MPIEXEC_POSTFLAGS}")
  add_test(NAME ${name}
    COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${T_NP} ${_pre} $<TARGET_FILE:${name}> ${_post})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 120)
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT} LABELS mpi PROCESSORS 2
    ENVIRONMENT "${ASAPP_MPI_TEST_ENV}")
endfunction()

asapp_add_mpi_test(mpi_seqlock_window_test NP 2 SOURCES seqlock_window_test.cc TIMEOUT 120)
asapp_add_mpi_test(mpi_busy_owner_test NP 2 SOURCES busy_owner_test.cc TIMEOUT 60)
# The transport contract of tests/transport/transport_contract.h, one robot per rank.
asapp_add_mpi_test(mpi_transport_contract_test NP 3 SOURCES transport_contract_test.cc TIMEOUT 60)
target_link_libraries(mpi_transport_contract_test PRIVATE asapp_transport_contract)

add_library(asapp_mpi_test_util STATIC mpi_test_util.cc)
target_link_libraries(asapp_mpi_test_util PUBLIC asapp_testing)
asapp_add_test(mpi_solve_test SOURCES mpi_solve_test.cc LABELS mpi TIMEOUT 300 ENVIRONMENT "${ASAPP_MPI_TEST_ENV}")
target_link_libraries(mpi_solve_test PRIVATE asapp_mpi_test_util nlohmann_json::nlohmann_json)
set_tests_properties(mpi_solve_test PROPERTIES PROCESSORS 2)

# Across hosts: network namespaces as hosts, traffic over TCP (needs root; skips otherwise).
add_test(NAME mpi_cross_host_test
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cross_host_test.sh $<TARGET_FILE:asapp_cli>
          $<TARGET_FILE:mpi_busy_owner_test> ${PROJECT_SOURCE_DIR}/data)
set_tests_properties(mpi_cross_host_test PROPERTIES LABELS mpi TIMEOUT 300 SKIP_RETURN_CODE 77 PROCESSORS 2
  ENVIRONMENT "${ASAPP_MPI_TEST_ENV}")
asapp_add_test(mpi_verify_test SOURCES mpi_verify_test.cc LABELS mpi TIMEOUT 300 ENVIRONMENT "${ASAPP_MPI_TEST_ENV}")
target_link_libraries(mpi_verify_test PRIVATE asapp_mpi_test_util nlohmann_json::nlohmann_json)
set_tests_properties(mpi_verify_test PROPERTIES PROCESSORS 2)
asapp_add_test(mpi_refine_test SOURCES mpi_refine_test.cc LABELS mpi TIMEOUT 300 ENVIRONMENT "${ASAPP_MPI_TEST_ENV}")
target_link_libraries(mpi_refine_test PRIVATE asapp_mpi_test_util nlohmann_json::nlohmann_json)
set_tests_properties(mpi_refine_test PROPERTIES PROCESSORS 2)
