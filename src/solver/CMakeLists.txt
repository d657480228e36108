# solver/: local steps, preconditioners (CHOLMOD lives only here), certifying solver.
target_sources(asapp PRIVATE
  certificate.cc
  certificate_assembler.cc
  certificate_kernels.cc
  certifying_solver.cc
  chordal_initialization.cc
  cholmod_factor.cc
  coarse_space.cc
  gnc.cc
  lifted_kernels.cc
  lifted_objective.cc
  local_gradient_step.cc
  local_objective.cc
  riemannian_trust_region.cc
  robot_certificate.cc
  robot_objective.cc
  robot_share.cc
  sparse_cholesky.cc
  lobpcg.cc
  team_certificate.cc
  team_objective.cc
  team_objective_coarse.cc
  tls_weights.cc
  tangent_hessian.cc
)
# Spectra (header-only Lanczos eigensolvers) is used by certificate.cc only: include path, no link.
target_include_directories(asapp PRIVATE ${SPECTRA_INCLUDE_DIR})
