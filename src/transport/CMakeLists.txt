# transport/: the seam's implementations (in-process network; MPI and LCM when built).
target_sources(asapp PRIVATE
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
