# transport/: the seam's implementations (in-process network; MPI and LCM when built).
target_sources(asapp PRIVATE
  id_translation.cc
  in_process_network.cc
)
