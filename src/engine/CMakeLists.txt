# engine/: team set-up and the in-process executors (sim, threads).
target_sources(asapp PRIVATE
  sim_executor.cc
  sync_executors.cc
  solve.cc
  agent_loop.cc
  robot_driver.cc
  agent_setup.cc
  solve_options.cc
  team.cc
  team_robust.cc
  team_gnc_rounds.cc
  team_refine.cc
  team_verify.cc
  verification_steps.cc
  threads_executor.cc
  process_team.cc
  process_chordal.cc
  process_gnc_rounds.cc
  process_refine.cc
  process_verify.cc
  robot_report_codec.cc
)
if(ASAPP_WITH_MPI)
  target_sources(asapp PRIVATE
    mpi_executor.cc
    mpi_certificate_link.cc
    mpi_snapshot.cc
    mpi_team.cc
  )
endif()
if(ASAPP_WITH_LCM)
  target_sources(asapp PRIVATE lcm_certificate_link.cc lcm_executor.cc lcm_team.cc lcm_team_gather.cc)
endif()
