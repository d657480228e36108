// `asapp solve --transport mpi`: one robot per MPI rank (README "MPI", docs/INTERFACES.md).
#ifndef ASAPP_APPS_SOLVE_MPI_H_
#define ASAPP_APPS_SOLVE_MPI_H_

#include <CLI/CLI.hpp>
#include <string>

#include "asapp/engine/solve_options.h"

namespace asapp::cli {

/// Flags only the mpi transport reads.
struct MpiCliFlags {
  double progress_period = 1e-3;  ///< --mpi-progress-period S: progress thread period, 0 = none
  double checkpoint_period = 0.0; ///< --checkpoint-period S: rank 0 writes DIR/checkpoint.g2o, 0 = never
};
void AddMpiFlags(CLI::App* solve, MpiCliFlags* flags);

/// --robot-graph: an existing file, or (mpi) a pattern whose "{robot}" each rank replaces by its
/// rank (every rank gets the same command line); RunSolveMpi reports a missing file per rank.
CLI::Validator RobotGraphPathCheck();

/// What RunSolveMpi needs from the solve command line.
struct MpiSolveRequest {
  std::string graph, initial, reference, out;
  bool certify = false;
  bool json = false;
  SolveOptions options;
  MpiCliFlags flags;
};

/// Runs the solve on this rank (initialises and finalises MPI); rank 0 writes the outputs. Every
/// rank returns rank 0's exit code (docs/INTERFACES.md "Exit codes").
int RunSolveMpi(const MpiSolveRequest& request);

}  // namespace asapp::cli

#endif  // ASAPP_APPS_SOLVE_MPI_H_
