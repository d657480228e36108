// The team's trust-region refinement in rounds (see engine/team_refine.h).
#include "engine/team_refine.h"

#include <algorithm>
#include <thread>

#include "asapp/solver/riemannian_trust_region.h"
#include "asapp/solver/team_objective.h"
#include "engine/executors_internal.h"

namespace asapp {
namespace {

// tCG iterations per trust-region step at most: the trace, the time limit and Ctrl-C are looked
// at between steps, so this bounds the rounds between two looks.
constexpr int kMaxRoundsPerStep = 1000;
// Steps in a row that hit that cap before every robot switches to its tangent Hessian block.
constexpr int kCappedStepsBeforeTangent = 2;
// Outer steps at most (a safety bound; the gradient tolerance or the time limit ends it first).
constexpr int kMaxSteps = 1000;

}  // namespace

RtrOptions RefineRtrOptions(const SolveOptions& options) {
  RtrOptions rtr;
  rtr.max_iterations = kMaxSteps;
  rtr.max_inner_iterations = kMaxRoundsPerStep;
  rtr.gradient_tolerance = options.RefineGradTol();
  // The user's target is the gradient norm: no scale-free stop before it (at a tight --grad-tol the
  // decrement test can fire first, and the asynchronous loop then could not finish the job).
  rtr.relative_decrement_tolerance = 0.0;
  return rtr;
}

bool RoundsEndTheRun(const std::optional<TerminationReason>& outcome, const SolveOptions& options) {
  return outcome && !(options.robust.enabled && *outcome == TerminationReason::kConverged);
}

std::unique_ptr<TeamObjective> MakeTeamObjective(Team& team, std::string* message) {
  std::vector<const LocalProblem*> problems;
  std::vector<const RobotView*> views;
  for (int a = 0; a < team.size(); ++a) {
    problems.push_back(&team.agent(a).problem());
    views.push_back(&team.agent(a).view());
  }
  auto objective = std::make_unique<TeamObjective>(problems, views);
  const int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (!objective->Setup(team.agent(0).options().step.precond_delta_relative, message, threads)) return nullptr;
  return objective;
}

Matrix GatherTeamVector(Team& team, const TeamObjective& objective, int rank) {
  Matrix X(rank, objective.total_cols()), X_a;
  for (int a = 0; a < team.size(); ++a) {
    team.agent(a).CopyState(&X_a);
    X.middleCols(objective.offset(a), objective.cols(a)) = X_a;
  }
  return X;
}

void ScatterTeamVector(const Matrix& X, const TeamObjective& objective, Team& team) {
  for (int a = 0; a < team.size(); ++a) team.agent(a).SetState(X.middleCols(objective.offset(a), objective.cols(a)));
}

double RoundSeconds(const SolveOptions& options) {
  return (options.Rate() > 0.0 ? 1.0 / options.Rate() : 0.0) + options.latency;
}

std::optional<TerminationReason> RefineInRounds(Team& team, const SolveOptions& options, const RoundClock& round_clock,
                                                const ProgressCallback& progress, const std::atomic<bool>* interrupt,
                                                SolveResult* result) {
  const TeamObjective* rounds = nullptr;  // the executor's time after the rounds so far
  const std::function<double()> clock = [&] { return round_clock(rounds ? rounds->traffic().exchanges : 0); };
  const double start = clock();
  std::string message;
  const std::unique_ptr<TeamObjective> owned = MakeTeamObjective(team, &message);
  if (!owned) {
    result->refine.method = "rtr";
    result->refine.termination = "factorization failed: " + message;
    return std::nullopt;  // the asynchronous loop still runs on the agents' own factors
  }
  TeamObjective& objective = *owned;
  rounds = &objective;
  objective.UseCoarseLevel(options.refine_coarse_levels);
  result->refine.coarse_levels = options.refine_coarse_levels;
  Matrix X = GatherTeamVector(team, objective, team.rank());

  std::optional<TerminationReason> stop;
  int capped_in_a_row = 0;
  double next_trace = clock(), next_progress = next_trace;
  RtrOptions rtr = RefineRtrOptions(options);
  if (!(options.time_limit - start > 0.0)) return TerminationReason::kTimeLimit;  // the start used it all
  // Wall-clock bound on threads; sim's time is virtual, checked between steps (the callback).
  if (options.executor != ExecutorKind::kSim) rtr.time_limit_s = options.time_limit - start;
  // MinimizeTrustRegion updates X in place: each accepted iterate goes to the agents (a stop
  // anywhere keeps it) and, every trace period, to the trace and progress, evaluated like the
  // loop's samples.
  int tcg_so_far = 0;
  // Ctrl-C inside a long inner solve (the time limit is the solver's own, time_limit_s).
  if (interrupt != nullptr) rtr.tcg_stop = [interrupt] { return interrupt->load(); };
  rtr.callback = [&](const RtrIterationSummary& it) {
    tcg_so_far += it.inner_iterations;
    if (it.accepted) ScatterTeamVector(X, objective, team);
    // Two steps in a row whose tCG ran out of iterations: the data-matrix blocks precondition
    // badly here; switch to the exact Hessian blocks (docs/REFINEMENT.md).
    capped_in_a_row = it.inner_iterations >= rtr.max_inner_iterations ? capped_in_a_row + 1 : 0;
    if (capped_in_a_row >= kCappedStepsBeforeTangent && !objective.using_tangent_preconditioner()) {
      objective.UseTangentPreconditioner();
      result->refine.tangent_from_iteration = it.iteration + 1;
    }
    const double now = clock();
    if (now >= next_trace) {
      const TraceSample s = team.Evaluate(team.Snapshot(), now, 0);
      result->trace.push_back(s);
      if (progress && options.progress_period > 0.0 && now >= next_progress) {
        SolveProgress p = MakeProgress(team, s);
        p.refine_iteration = it.iteration;
        p.refine_tcg = tcg_so_far;
        progress(p);
        next_progress = now + options.progress_period;
      }
      next_trace = now + options.trace_period;
    }
    if (interrupt != nullptr && interrupt->load()) stop = TerminationReason::kInterrupted;
    if (!stop && now >= options.time_limit) stop = TerminationReason::kTimeLimit;  // sim: virtual time
    return !stop.has_value();
  };
  const RtrSummary summary = MinimizeTrustRegion(objective, rtr, &X);
  ScatterTeamVector(X, objective, team);
  team.ExchangeSeparatorsOnce(clock());

  const TeamTraffic& traffic = objective.traffic();
  for (int a = 0; a < team.size(); ++a) {
    const auto k = static_cast<std::size_t>(a);
    team.agent(a).CountRoundTraffic(traffic.messages_sent[k], traffic.bytes_sent[k]);
  }
  RefineReport& report = result->refine;
  report.method = "rtr";
  report.termination = RtrTerminationName(summary.termination);
  report.iterations = summary.iterations;
  report.tcg_iterations = summary.inner_iterations;
  report.exchanges = traffic.exchanges;
  report.seconds = clock() - start;
  report.lifted_cost = summary.final_cost;
  report.gradnorm = summary.final_gradient_norm;
  if (stop) return stop;
  if (summary.termination == RtrTerminationReason::kGradientTolerance) return TerminationReason::kConverged;
  if (clock() >= options.time_limit) return TerminationReason::kTimeLimit;
  return std::nullopt;
}

}  // namespace asapp
