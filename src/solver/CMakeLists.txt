# solver/: local steps, preconditioners (CHOLMOD lives only here), certifying solver.
target_sources(asapp PRIVATE
  local_gradient_step.cc
  sparse_cholesky.cc
)
