cmake_minimum_required(VERSION 3.25)
project(asapp VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Asynchronous parallel distributed pose graph optimization")

# Install and test only when we are the top-level project (not when vendored).
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(ASAPP_MASTER_PROJECT ON)
else()
  set(ASAPP_MASTER_PROJECT OFF)
endif()

option(ASAPP_WITH_MPI "Build the MPI one-sided (RMA) transport" ON)
option(ASAPP_WITH_LCM "Build the LCM transport" ON)
option(ASAPP_INSTALL "Generate the install target" ${ASAPP_MASTER_PROJECT})
option(ASAPP_WARNINGS_AS_ERRORS "Treat compiler warnings as errors on asapp targets" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CHOLMOD REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
# Spectra: header-only Lanczos eigensolvers (Debian libspectra-dev) for the optimality certificate.
find_package(Spectra CONFIG QUIET)
if(TARGET Spectra::Spectra)
  get_target_property(SPECTRA_INCLUDE_DIR Spectra::Spectra INTERFACE_INCLUDE_DIRECTORIES)
else()
  find_path(SPECTRA_INCLUDE_DIR Spectra/SymEigsSolver.h REQUIRED)
endif()
if(ASAPP_WITH_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
endif()
if(ASAPP_WITH_LCM)
  find_package(LCM REQUIRED)
  find_package(OpenSSL REQUIRED COMPONENTS Crypto)  # message authentication of LCM teams
endif()

configure_file(cmake/config.h.in ${PROJECT_BINARY_DIR}/include/asapp/config.h @ONLY)

add_subdirectory(src)
add_subdirectory(apps)

include(CTest)
if(BUILD_TESTING AND ASAPP_MASTER_PROJECT)
  add_subdirectory(tests)
endif()

if(ASAPP_INSTALL)
  include(CMakePackageConfigHelpers)
  install(DIRECTORY include/asapp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
  install(FILES ${PROJECT_BINARY_DIR}/include/asapp/config.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/asapp)
  install(EXPORT asappTargets NAMESPACE asapp:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/asapp)
  configure_package_config_file(cmake/asappConfig.cmake.in
    ${PROJECT_BINARY_DIR}/asappConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/asapp)
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/asappConfigVersion.cmake
    COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/asappConfig.cmake ${PROJECT_BINARY_DIR}/asappConfigVersion.cmake
    ${PROJECT_SOURCE_DIR}/cmake/FindCHOLMOD.cmake ${PROJECT_SOURCE_DIR}/cmake/FindLCM.cmake
    DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/asapp)
endif()
