# transport/: the seam's implementations (in-process network; MPI and LCM when built).
target_sources(asapp PRIVATE
  fault_injection.cc
  id_translation.cc
  in_process_network.cc
)
if(ASAPP_WITH_MPI)
  target_sources(asapp PRIVATE
    mpi/mpi_env.cc
    mpi/mpi_progress.cc
    mpi/mpi_transport.cc
    mpi/seqlock_window.cc
  )
endif()

if(ASAPP_WITH_LCM)
  # LCM message types (package asapp_lcm), generated with lcm-gen at build time.
  set(ASAPP_LCM_TYPES
    ${CMAKE_CURRENT_SOURCE_DIR}/lcm/types/separators_t.lcm
    ${CMAKE_CURRENT_SOURCE_DIR}/lcm/types/status_t.lcm
    ${CMAKE_CURRENT_SOURCE_DIR}/lcm/types/hello_t.lcm
    ${CMAKE_CURRENT_SOURCE_DIR}/lcm/types/team_t.lcm
    ${CMAKE_CURRENT_SOURCE_DIR}/lcm/types/gather_t.lcm
    ${CMAKE_CURRENT_SOURCE_DIR}/lcm/types/verify_t.lcm)
  set(ASAPP_LCM_GEN_DIR ${PROJECT_BINARY_DIR}/lcmtypes CACHE INTERNAL "lcm-gen output of asapp's types")
  set(ASAPP_LCM_TYPES ${ASAPP_LCM_TYPES} CACHE INTERNAL "asapp's .lcm files")
  asapp_lcm_gen_cpp(asapp_lcm_headers ${ASAPP_LCM_GEN_DIR} ${ASAPP_LCM_TYPES})
  add_custom_target(asapp_lcm_types DEPENDS ${asapp_lcm_headers})
  add_dependencies(asapp asapp_lcm_types)
  target_sources(asapp PRIVATE
    lcm/lcm_admission.cc
    lcm/lcm_auth.cc
    lcm/lcm_options.cc
    lcm/lcm_transport.cc
    lcm/lcm_wire.cc
  )
  target_include_directories(asapp PRIVATE ${ASAPP_LCM_GEN_DIR})
  # --team-key: HMAC-SHA256 from OpenSSL's libcrypto (Debian libssl-dev).
  target_link_libraries(asapp PRIVATE OpenSSL::Crypto)
endif()
