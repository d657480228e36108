# transport/: the seam's implementations (in-process network; MPI and LCM when built).
target_sources(asapp PRIVATE
  in_process_network.cc
)
