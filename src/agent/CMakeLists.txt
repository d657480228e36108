# agent/: one robot's asynchronous loop, its cache, initialisation pieces and step size.
target_sources(asapp PRIVATE
  agent.cc
  agent_robust.cc
  robust_weights.cc
  distributed_chordal.cc
  chordal_krylov.cc
  local_initialization.cc
  neighbour_cache.cc
  sample_reservoir.cc
  step_size.cc
)
