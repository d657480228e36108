# solver/: local steps, preconditioners (CHOLMOD lives only here), certifying solver.
target_sources(asapp PRIVATE
  sparse_cholesky.cc
)
