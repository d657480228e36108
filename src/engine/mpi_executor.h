/// \file
/// SolveMpi: the `mpi` executor, one robot per MPI rank (rank K runs robot K). Checks ranks ==
/// robots, builds this rank's RobotView (from the whole graph, or from its per-robot graph), then
/// runs the process lifecycle (process_team.h) on MpiTeam's collectives (mpi_team.h): start-up
/// and end are collective, the loop makes no collective call. Rank 0 gathers the team and fills
/// the SolveResult exactly like the in-process executors. Internal (includes <mpi.h>; the CLI's
/// `--transport mpi` is the public way in).
#ifndef ASAPP_ENGINE_MPI_EXECUTOR_H_
#define ASAPP_ENGINE_MPI_EXECUTOR_H_

#include <mpi.h>

#include <atomic>
#include <functional>
#include <string>

#include "asapp/engine/executors.h"
#include "transport/mpi/mpi_transport.h"

namespace asapp {

/// What one rank brings to an MPI solve.
struct MpiSolveInput {
  /// The whole graph: on every rank without robot_graph; on rank 0 always (evaluation, outputs).
  const PoseGraph* graph = nullptr;
  /// This rank's per-robot graph (--robot-graph), or null to cut the part from `graph`.
  const PoseGraph* robot_graph = nullptr;
  /// Warm start in the order of the graph this rank optimises (robot_graph or graph), or null.
  const Poses* warm_start = nullptr;
};

/// Options of the mpi executor beyond SolveOptions.
struct MpiExecutorOptions {
  mpi::MpiTransportOptions transport;
  /// Rank 0, every checkpoint_period seconds (0: never): the team's newest complete snapshot
  /// (lifted, global order), its time and update count, for --checkpoint-period. Called on the
  /// trace sampler's thread, so a rank that dies later leaves the others' work on disk.
  double checkpoint_period = 0.0;
  std::function<void(const Matrix& X, double time_s, std::uint64_t updates)> checkpoint;
};

/// Thrown (on every rank alike) when the number of ranks differs from options.robots.
class MpiUsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// See file comment. Collective over `comm`. Rank 0's result is complete; other ranks get only
/// termination, message and their own robot report. Setup failures on any rank give every rank
/// kFailed with the first failing rank's message. Throws MpiUsageError for ranks != robots and
/// InvalidInput for bad options (the same on every rank).
SolveResult SolveMpi(MPI_Comm comm, const MpiSolveInput& input, const SolveOptions& options,
                     const MpiExecutorOptions& mpi_options, const ProgressCallback& progress = {},
                     const std::atomic<bool>* interrupt = nullptr);

}  // namespace asapp

#endif  // ASAPP_ENGINE_MPI_EXECUTOR_H_
