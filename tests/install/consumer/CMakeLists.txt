# A stand-alone project that uses an installed asapp through find_package (tests/install).
cmake_minimum_required(VERSION 3.25)
project(asapp_consumer LANGUAGES CXX)

find_package(asapp ${ASAPP_EXPECTED_VERSION} REQUIRED)
message(STATUS "asapp_DIR=${asapp_DIR}")
if(NOT TARGET asapp::asapp)
  message(FATAL_ERROR "find_package(asapp) did not define asapp::asapp")
endif()

# One translation unit that includes every installed header: each must compile on its own
# include path (no header may need a file that was not installed).
get_target_property(asapp_includes asapp::asapp INTERFACE_INCLUDE_DIRECTORIES)
list(GET asapp_includes 0 asapp_include_dir)
file(GLOB_RECURSE asapp_headers RELATIVE ${asapp_include_dir} ${asapp_include_dir}/asapp/*.h)
if(NOT asapp_headers)
  message(FATAL_ERROR "no installed headers under ${asapp_include_dir}/asapp")
endif()
set(all_headers_source "// Generated: includes every installed asapp header.\n")
foreach(header IN LISTS asapp_headers)
  string(APPEND all_headers_source "#include \"${header}\"\n")
endforeach()
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/all_headers.cc "${all_headers_source}")

add_executable(asapp_consumer main.cc ${CMAKE_CURRENT_BINARY_DIR}/all_headers.cc)
target_link_libraries(asapp_consumer PRIVATE asapp::asapp)
