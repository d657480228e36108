// The `mpi` executor (see engine/mpi_executor.h): this rank's view, then the process
// lifecycle (process_team.h) on MpiTeam's collectives.
#include "engine/mpi_executor.h"

#include <optional>

#include "asapp/common/errors.h"
#include "engine/agent_setup.h"
#include "asapp/graph/robot_graph.h"
#include "transport/mpi/mpi_env.h"
#include "mpi_team.h"
#include "process_team.h"

namespace asapp {
namespace {

/// This rank's robot view, from its per-robot graph or cut from the whole graph.
RobotView MakeRankView(const MpiSolveInput& input, const SolveOptions& options, int rank, int size) {
  const PoseGraph* own_graph = input.robot_graph != nullptr ? input.robot_graph : input.graph;
  if (own_graph == nullptr || (rank == 0 && input.graph == nullptr)) throw InvalidInput("missing graph");
  RequireRankFits(options, own_graph->dim());
  if (input.robot_graph != nullptr) return MakeViewFromRobotGraph(*input.robot_graph, rank, size);
  const Partition partition = PartitionGraph(*input.graph, input.graph->HasSymbolKeys() ? 0 : size);
  if (partition.num_robots != size)
    throw InvalidInput("expected --robots " + std::to_string(partition.num_robots) +
                       " (the graph's symbol keys name that many robots), found '" + std::to_string(size) + "'");
  return MakeRobotView(*input.graph, partition, rank);
}

}  // namespace

SolveResult SolveMpi(MPI_Comm comm, const MpiSolveInput& input, const SolveOptions& options,
                     const MpiExecutorOptions& mpi_options, const ProgressCallback& progress,
                     const std::atomic<bool>* interrupt) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  if (size != options.robots)
    throw MpiUsageError("expected as many MPI ranks as robots (mpirun -np " + std::to_string(options.robots) +
                        " for --robots " + std::to_string(options.robots) + "), found " + std::to_string(size) +
                        " ranks");
  std::string error;
  if (!options.IsValid(&error)) throw InvalidInput(error);
  RobotView view;
  bool ok = true;
  try {
    view = MakeRankView(input, options, rank, size);
  } catch (const std::exception& e) {
    ok = false;
    error = e.what();
  }
  if (!mpi::AllOk(comm, ok, &error)) throw InvalidInput(error);

  const PoseGraph& own_graph = input.robot_graph != nullptr ? *input.robot_graph : *input.graph;
  std::optional<Partition> partition;
  std::optional<LiftedProblem> problem;
  TeamEvaluation evaluation;
  if (rank == 0) {
    partition.emplace(PartitionGraph(*input.graph, input.graph->HasSymbolKeys() ? 0 : size));
    problem.emplace(*input.graph);
    evaluation = {input.graph, &*partition, &*problem};
  }
  MpiTeam team(comm, input.graph, own_graph, evaluation.problem, options, mpi_options.transport, progress, interrupt);
  if (rank == 0) team.SetCheckpoint(mpi_options.checkpoint_period, mpi_options.checkpoint);
  ProcessRobotRun run =
      RunProcessRobot(team, view, own_graph, rank, options, input.warm_start, rank == 0 ? &evaluation : nullptr);
  run.result.executor = ExecutorName(ExecutorKind::kMpi);
  return std::move(run.result);
}

}  // namespace asapp
