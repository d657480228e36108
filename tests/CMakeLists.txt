# Test suite: one gtest executable per test file, registered with asapp_add_test (cmake/AsappTesting.cmake).
find_package(GTest 1.10 REQUIRED)
include(AsappTesting)

add_library(asapp_testing STATIC testing/test_util.cc testing/reference_cost.cc)
target_include_directories(asapp_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(asapp_testing PUBLIC asapp_internal GTest::gtest GTest::gmock)
target_compile_definitions(asapp_testing PUBLIC
  ASAPP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ASAPP_CLI_PATH="$<TARGET_FILE:asapp_cli>")
add_dependencies(asapp_testing asapp_cli)

add_subdirectory(common)
add_subdirectory(geometry)
add_subdirectory(graph)
add_subdirectory(problem)
add_subdirectory(solver)
add_subdirectory(agent)
add_subdirectory(engine)
add_subdirectory(transport)
if(ASAPP_WITH_MPI)
  add_subdirectory(mpi)
endif()
add_subdirectory(apps)
add_subdirectory(install)
