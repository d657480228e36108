# Install check: `cmake --install` this build tree into a temporary prefix, then configure, build and
# run a small consumer project that uses find_package(asapp) (install_test.cmake does the steps).
if(ASAPP_INSTALL)
  add_test(NAME install_find_package_test
    COMMAND ${CMAKE_COMMAND}
      -DASAPP_BUILD_DIR=${PROJECT_BINARY_DIR}
      -DASAPP_VERSION=${PROJECT_VERSION}
      -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_test
      -DGENERATOR=${CMAKE_GENERATOR}
      -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
      -DBUILD_TYPE=$<CONFIG>
      "-DEXTRA_PREFIX_PATH=${CMAKE_PREFIX_PATH}"
      -DDATA_FILE=${PROJECT_SOURCE_DIR}/data/tiny_2d.g2o
      -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
  set_tests_properties(install_find_package_test PROPERTIES TIMEOUT 300 LABELS install)
endif()
