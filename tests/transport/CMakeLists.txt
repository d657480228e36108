# The transport contract (transport_contract.h): its checks are compiled once into an object
# library, so that the TEST_P registrations reach every program that links it although nothing
# names them. This directory's program instantiates them on the in-process network and LCM over
# memq://, tests/mpi's mpi_transport_contract_test on MpiTransport.
add_library(asapp_transport_contract OBJECT transport_contract.cc)
target_link_libraries(asapp_transport_contract PUBLIC asapp_testing GTest::gtest)
asapp_target_warnings(asapp_transport_contract)

asapp_add_test(transport_contract_test SOURCES transport_contract_test.cc TIMEOUT 60)
target_link_libraries(transport_contract_test PRIVATE asapp_transport_contract)
if(ASAPP_WITH_LCM)
  target_link_libraries(transport_contract_test PRIVATE LCM::lcm)
  set_tests_properties(transport_contract_test PROPERTIES LABELS lcm)
endif()

asapp_add_test(transport_in_process_network_test SOURCES in_process_network_test.cc TIMEOUT 60)
asapp_add_test(transport_id_translation_test SOURCES id_translation_test.cc TIMEOUT 60)
asapp_add_test(transport_fault_injection_test SOURCES fault_injection_test.cc TIMEOUT 60)

if(ASAPP_WITH_LCM)
  # LCM: memq unit tests, and multi-process runs inside network namespaces the tests create.
  asapp_add_test(transport_lcm_test SOURCES lcm_transport_test.cc LABELS lcm TIMEOUT 120)
  add_dependencies(transport_lcm_test asapp_lcm_types)
  target_include_directories(transport_lcm_test PRIVATE ${ASAPP_LCM_GEN_DIR} ${PROJECT_SOURCE_DIR}/src/transport/lcm)
  target_link_libraries(transport_lcm_test PRIVATE LCM::lcm)
  asapp_add_test(transport_lcm_security_test SOURCES lcm_security_test.cc LABELS lcm TIMEOUT 60)
  add_dependencies(transport_lcm_security_test asapp_lcm_types)
  target_include_directories(transport_lcm_security_test PRIVATE ${ASAPP_LCM_GEN_DIR} ${PROJECT_SOURCE_DIR}/src/transport/lcm)
  target_link_libraries(transport_lcm_security_test PRIVATE LCM::lcm)
endif()

if(ASAPP_WITH_LCM)
  # A decoder of every asapp message on a team's channels (the logger/logplayer test's listener).
  add_executable(asapp_lcm_listen lcm_listen_tool.cc)
  add_dependencies(asapp_lcm_listen asapp_lcm_types)
  target_include_directories(asapp_lcm_listen PRIVATE ${ASAPP_LCM_GEN_DIR} ${PROJECT_SOURCE_DIR}/src/transport/lcm)
  target_link_libraries(asapp_lcm_listen PRIVATE asapp::asapp LCM::lcm)

  asapp_add_test(transport_lcm_multiprocess_test SOURCES lcm_multiprocess_test.cc netns_util.cc LABELS lcm TIMEOUT 240)
  target_compile_definitions(transport_lcm_multiprocess_test PRIVATE
    ASAPP_LCM_LISTEN_PATH="$<TARGET_FILE:asapp_lcm_listen>")
  add_dependencies(transport_lcm_multiprocess_test asapp_lcm_listen)
  asapp_add_test(transport_lcm_robust_test SOURCES lcm_robust_test.cc netns_util.cc LABELS lcm TIMEOUT 180)
  asapp_add_test(transport_lcm_verify_test SOURCES lcm_verify_test.cc netns_util.cc LABELS lcm TIMEOUT 180)
  target_link_libraries(transport_lcm_verify_test PRIVATE nlohmann_json::nlohmann_json)
  asapp_add_test(transport_lcm_refine_test SOURCES lcm_refine_test.cc netns_util.cc LABELS lcm TIMEOUT 300)
  target_link_libraries(transport_lcm_refine_test PRIVATE nlohmann_json::nlohmann_json)

  # A hostile peer: forgeries of every kind on a team's channels (the hostile-peer test's forger).
  add_executable(asapp_lcm_forge lcm_forge_tool.cc)
  add_dependencies(asapp_lcm_forge asapp_lcm_types)
  target_include_directories(asapp_lcm_forge PRIVATE ${ASAPP_LCM_GEN_DIR} ${PROJECT_SOURCE_DIR}/src/transport/lcm)
  target_link_libraries(asapp_lcm_forge PRIVATE asapp_internal LCM::lcm)
  asapp_add_test(transport_lcm_hostile_test SOURCES lcm_hostile_test.cc netns_util.cc LABELS lcm TIMEOUT 240)
  target_compile_definitions(transport_lcm_hostile_test PRIVATE ASAPP_LCM_FORGE_PATH="$<TARGET_FILE:asapp_lcm_forge>")
  add_dependencies(transport_lcm_hostile_test asapp_lcm_forge)
endif()
