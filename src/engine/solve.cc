// SolveInProcess: partition, team set-up, initialisation, and dispatch to an executor.
#include <algorithm>
#include <cmath>
#include <random>
#include <thread>

#include "asapp/common/errors.h"
#include "asapp/engine/executors_internal.h"
#include "asapp/geometry/lifted.h"
#include "asapp/solver/local_gradient_step.h"

namespace asapp {

bool AllDone(Team& team) {
  for (int a = 0; a < team.size(); ++a)
    if (!team.agent(a).done()) return false;
  return true;
}

bool AllReachedLimit(Team& team, std::uint64_t limit) {
  for (int a = 0; a < team.size(); ++a)
    if (team.agent(a).updates() < limit) return false;
  return true;
}

std::optional<TerminationReason> StopReason(Team& team, const SolveOptions& options, const std::atomic<bool>* interrupt) {
  if (AllDone(team)) return TerminationReason::kConverged;
  if (options.max_updates > 0 && AllReachedLimit(team, options.max_updates)) return TerminationReason::kIterationLimit;
  if (interrupt != nullptr && interrupt->load()) return TerminationReason::kInterrupted;
  return std::nullopt;
}

SolveProgress MakeProgress(Team& team, const TraceSample& s) {
  SolveProgress p;
  p.time_s = s.time_s;
  p.updates = s.updates;
  p.lifted_cost = s.lifted_cost;
  p.gradnorm = s.gradnorm;
  for (int a = 0; a < team.size(); ++a) p.robots_done += team.agent(a).done() ? 1 : 0;
  return p;
}

namespace {

/// Per-robot update rate of `--rate 0` on this machine: time a few steps of robot 0's update on
/// a copy of its problem, and share the cores among the robots' threads.
double CalibrateRate(const Team& team, const SolveOptions& options) {
  const RobotView& view = team.views().front();
  const LocalProblem problem(view);
  LocalGradientStepper stepper;
  LocalStepOptions so;
  so.precondition = options.precondition;
  so.step = 1e-9;  // keep the copy where it is
  std::string message;
  if (!stepper.Initialize(problem, so, &message)) return options.rate_hz;
  std::mt19937 rng(static_cast<std::mt19937::result_type>(options.seed));
  Matrix X = RandomLiftedPoint(options.rank, view.dim, static_cast<Index>(view.own_poses.size()), rng);
  const Matrix Xhat = Matrix::Zero(options.rank, (view.dim + 1) * static_cast<Index>(view.neighbour_poses.size()));
  constexpr int kSteps = 50;
  stepper.Step(Xhat, &X);
  const WallTimer timer;
  for (int k = 0; k < kSteps; ++k) stepper.Step(Xhat, &X);
  const double per_step = std::max(1e-7, timer.Seconds() / kSteps);
  const double cores = std::max(1u, std::thread::hardware_concurrency());
  return std::min(1.0, cores / team.size()) / per_step;
}

}  // namespace

SolveResult SolveInProcess(const PoseGraph& graph, const SolveOptions& options, const Poses* warm_start,
                           const ProgressCallback& progress, const std::atomic<bool>* interrupt) {
  SolveResult result;
  result.executor = ExecutorName(options.executor);
  std::string error;
  if (!options.IsValid(&error)) throw InvalidInput(error);
  if (options.rank < graph.dim())
    throw InvalidInput("expected --rank >= " + std::to_string(graph.dim()) + " for a " + std::to_string(graph.dim()) +
                       "D graph, found '" + std::to_string(options.rank) + "'");
  if (options.executor != ExecutorKind::kSim && options.executor != ExecutorKind::kThreads)
    throw InvalidInput("transport '" + ExecutorName(options.executor) + "' does not run in-process");
  const Partition partition = PartitionGraph(graph, graph.HasSymbolKeys() ? 0 : options.robots);
  if (graph.HasSymbolKeys() && partition.num_robots != options.robots)
    throw InvalidInput("expected --robots " + std::to_string(partition.num_robots) +
                       " (the graph's symbol keys name that many robots), found '" + std::to_string(options.robots) + "'");
  Team team(graph, partition, options, warm_start);
  const bool concurrent = options.executor == ExecutorKind::kThreads;
  const double measured_rate = (concurrent && options.rate_hz == 0.0) ? CalibrateRate(team, options) : 0.0;
  if (!team.Prepare(concurrent, measured_rate, &result)) return result;
  if (!team.InitialiseByRounds(&result)) return result;
  if (options.executor == ExecutorKind::kSim) {
    RunSimulated(team, options, progress, interrupt, &result);
  } else {
    RunThreads(team, options, progress, interrupt, &result);
  }
  team.Finish(team.Snapshot(), &result);
  if (!std::isfinite(result.lifted_cost) || !std::isfinite(result.gradnorm)) {
    result.termination = TerminationReason::kFailed;
    result.message = "the iterate diverged (non-finite cost): try a smaller --step";
  }
  return result;
}

}  // namespace asapp
