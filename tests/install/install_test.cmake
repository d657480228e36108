# cmake -P script run by ctest (see CMakeLists.txt): install, build a find_package consumer, run it.
foreach(var ASAPP_BUILD_DIR ASAPP_VERSION CONSUMER_SOURCE_DIR WORK_DIR GENERATOR CXX_COMPILER DATA_FILE)
  if(NOT DEFINED ${var} OR "${${var}}" STREQUAL "")
    message(FATAL_ERROR "install_test.cmake: -D${var}=... is required")
  endif()
endforeach()
if(NOT BUILD_TYPE)
  set(BUILD_TYPE Release)
endif()

set(prefix ${WORK_DIR}/prefix)
set(consumer_build ${WORK_DIR}/consumer-build)
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})

# Runs a command; on failure prints its output and stops. The output is left in <step>_OUT.
function(run_step step)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "install test: step '${step}' failed (${rc}):\n${ARGN}\n--- stdout\n${out}\n--- stderr\n${err}")
  endif()
  set(${step}_OUT "${out}${err}" PARENT_SCOPE)
endfunction()

run_step(install ${CMAKE_COMMAND} --install ${ASAPP_BUILD_DIR} --prefix ${prefix} --config ${BUILD_TYPE})

# The package files and headers a consumer needs.
file(GLOB_RECURSE config_files ${prefix}/*/asappConfig.cmake)
if(NOT config_files)
  message(FATAL_ERROR "install test: no asappConfig.cmake under ${prefix}")
endif()
foreach(header asapp/config.h asapp/graph/g2o_io.h asapp/common/errors.h asapp/engine/executors.h
               asapp/engine/solve_options.h asapp/engine/solve_result.h asapp/solver/certifying_solver.h
               asapp/transport/transport.h)
  if(NOT EXISTS ${prefix}/include/${header})
    message(FATAL_ERROR "install test: ${prefix}/include/${header} was not installed")
  endif()
endforeach()

# Installed headers are the public API only: no MPI or LCM header is included by any of them, and
# the internal headers (MPI transport, executor glue under src/) are not installed.
file(GLOB_RECURSE installed_headers ${prefix}/include/asapp/*.h)
foreach(header IN LISTS installed_headers)
  file(STRINGS ${header} bad_includes REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"](mpi\\.h|lcm/)")
  if(bad_includes)
    message(FATAL_ERROR "install test: ${header} includes ${bad_includes}")
  endif()
endforeach()
foreach(internal asapp/transport/mpi asapp/engine/mpi_executor.h asapp/engine/executors_internal.h
                 asapp/engine/agent_setup.h asapp/engine/team.h)
  if(EXISTS ${prefix}/include/${internal})
    message(FATAL_ERROR "install test: internal ${internal} was installed")
  endif()
endforeach()

run_step(configure ${CMAKE_COMMAND} -S ${CONSUMER_SOURCE_DIR} -B ${consumer_build} -G ${GENERATOR}
  -DCMAKE_BUILD_TYPE=${BUILD_TYPE} -DCMAKE_CXX_COMPILER=${CXX_COMPILER}
  "-DCMAKE_PREFIX_PATH=${prefix};${EXTRA_PREFIX_PATH}"
  -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF -DASAPP_EXPECTED_VERSION=${ASAPP_VERSION})
string(FIND "${configure_OUT}" "asapp_DIR=${prefix}/" found_at)
if(found_at EQUAL -1)
  message(FATAL_ERROR "install test: the consumer did not use the installed package:\n${configure_OUT}")
endif()

run_step(build ${CMAKE_COMMAND} --build ${consumer_build} --config ${BUILD_TYPE} -j2)

find_program(consumer NAMES asapp_consumer PATHS ${consumer_build} ${consumer_build}/${BUILD_TYPE} NO_DEFAULT_PATH)
if(NOT consumer)
  message(FATAL_ERROR "install test: asapp_consumer was not built in ${consumer_build}")
endif()
run_step(run ${consumer} ${DATA_FILE})
set(expected "asapp ${ASAPP_VERSION}: 12 poses, 14 edges")
string(FIND "${run_OUT}" "${expected}" found_at)
if(found_at EQUAL -1)
  message(FATAL_ERROR "install test: expected '${expected}' from the consumer, got:\n${run_OUT}")
endif()

# The installed command-line tool runs too.
run_step(cli ${prefix}/bin/asapp --version)
string(FIND "${cli_OUT}" "asapp ${ASAPP_VERSION}" found_at)
if(found_at EQUAL -1)
  message(FATAL_ERROR "install test: installed asapp --version printed:\n${cli_OUT}")
endif()
message(STATUS "install test passed: ${run_OUT}")
