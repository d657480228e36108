// SolveInProcess: partition, team set-up, initialisation, and dispatch to an executor.
#include <algorithm>
#include <cmath>

#include "asapp/common/errors.h"
#include "engine/agent_setup.h"
#include "engine/executors_internal.h"
#include "engine/team_refine.h"
#include "engine/team_verify.h"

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
  if (team.agent(0).robust().enabled()) {
    p.gnc_stage = 0;
    for (int a = 0; a < team.size(); ++a) {
      const Agent& agent = team.agent(a);
      p.gnc_stage = std::max(p.gnc_stage, agent.robust_stage());
      p.gnc_rejected += agent.robust_rejected();
      p.gnc_settled += agent.robust_settled() ? 1 : 0;
    }
  }
  return p;
}

SolveResult SolveInProcess(const PoseGraph& graph, const SolveOptions& options, const Poses* warm_start,
                           const ProgressCallback& progress, const std::atomic<bool>* interrupt) {
  SolveResult result;
  result.executor = ExecutorName(options.executor);
  std::string error;
  if (!options.IsValid(&error)) throw InvalidInput(error);
  RequireRankFits(options, graph.dim());
  if (options.executor != ExecutorKind::kSim && options.executor != ExecutorKind::kThreads)
    throw InvalidInput("transport '" + ExecutorName(options.executor) + "' does not run in-process");
  const Partition partition = PartitionGraph(graph, graph.HasSymbolKeys() ? 0 : options.robots);
  if (graph.HasSymbolKeys() && partition.num_robots != options.robots)
    throw InvalidInput("expected --robots " + std::to_string(partition.num_robots) +
                       " (the graph's symbol keys name that many robots), found '" + std::to_string(options.robots) + "'");
  Team team(graph, partition, options, warm_start);
  const bool concurrent = options.executor == ExecutorKind::kThreads;
  const double measured_rate = (concurrent && options.Rate() == 0.0)
                                   ? CoreShare(team.size()) * MeasureStepRate(team.views().front(), options, 1000.0)
                                   : 0.0;
  if (!team.Prepare(concurrent, measured_rate, &result)) return result;
  if (!team.InitialiseByRounds(&result)) return result;
  const ExecutorRun run = [&](Team& t, const SolveOptions& o, SolveResult* r) {
    if (o.executor == ExecutorKind::kSim) {
      RunSimulated(t, o, progress, interrupt, r);
    } else {
      RunThreads(t, o, progress, interrupt, r);
    }
  };
  run(team, options, &result);
  if (options.verify) VerifyAndClimb(team, options, run, interrupt, &result);
  team.Finish(team.Snapshot(), &result);
  ReportRobustStages(options, &result);
  if (!std::isfinite(result.lifted_cost) || !std::isfinite(result.gradnorm)) {
    result.termination = TerminationReason::kFailed;
    result.message = "the iterate diverged (non-finite cost): try a smaller --step";
  }
  return result;
}

}  // namespace asapp
