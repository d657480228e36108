asapp_add_test(transport_in_process_network_test SOURCES in_process_network_test.cc TIMEOUT 60)

if(ASAPP_WITH_LCM)
  # LCM: memq unit tests, and multi-process runs inside network namespaces the tests create.
  asapp_add_test(transport_lcm_test SOURCES lcm_transport_test.cc LABELS lcm TIMEOUT 120)
  add_dependencies(transport_lcm_test asapp_lcm_types)
  target_include_directories(transport_lcm_test PRIVATE ${ASAPP_LCM_GEN_DIR} ${PROJECT_SOURCE_DIR}/src/transport/lcm)
  target_link_libraries(transport_lcm_test PRIVATE LCM::lcm)
endif()
