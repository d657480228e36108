// The team refinement in rounds in a process executor (see engine/process_refine.h).
#include "engine/process_refine.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "asapp/common/logging.h"
#include "asapp/solver/riemannian_trust_region.h"
#include "asapp/solver/robot_objective.h"
#include "asapp/engine/robot_driver.h"

namespace asapp {
namespace {

// As the in-process refinement (team_refine.cc): tCG iterations per step and steps at most.
constexpr int kMaxRoundsPerStep = 1000;
constexpr int kMaxSteps = 1000;

double SecondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

RefineReport RefineProcessRobot(TeamCollectives& team, Agent& agent, const SolveOptions& options,
                                const AgentLoopResult& loop, const std::function<double()>& seconds_left) {
  RefineReport report;
  report.method = "rtr";
  report.coarse_levels = options.refine_coarse_levels;
  const auto start = std::chrono::steady_clock::now();
  const int robot = agent.robot();
  std::unique_ptr<CertificateLink> link = team.OpenCertificateLink(agent);
  if (!link) {
    report.termination = "unsupported";
    return report;
  }
  try {
    // Every robot initialised and factorized, or nobody refines (one team maximum).
    RobotObjective objective(agent.problem(), agent.view(), options.robots, *link);
    std::string why;
    const bool ok = loop.team_ready && objective.Setup(agent.options().step.precond_delta_relative, &why);
    if (link->Max(ok ? 0.0 : 1.0) > 0.0) {
      report.termination = loop.team_ready ? "factorization failed" : "not initialised";
      if (!why.empty()) Log(LogLevel::kSummary, "refine: robot " + std::to_string(robot) + ": " + why);
      return report;
    }
    objective.UseCoarseLevel(options.refine_coarse_levels);
    Matrix X_a;
    agent.CopyState(&X_a);
    RtrOptions rtr;
    rtr.max_iterations = kMaxSteps;
    rtr.max_inner_iterations = kMaxRoundsPerStep;
    rtr.gradient_tolerance = options.RefineGradTol();
    rtr.relative_decrement_tolerance = 0.0;  // the gradient norm is the user's target
    double stopped = 0.0;  // the team's verdict: 1 time limit, 2 interrupted (the larger wins)
    rtr.callback = [&](const RtrIterationSummary& it) {
      const double mine = team.Interrupted() ? 2.0 : seconds_left() <= 0.0 ? 1.0 : 0.0;
      stopped = objective.TeamMax(mine);
      const bool stop = stopped > 0.0;
      if (robot == 0 && options.progress_period > 0.0)
        Log(LogLevel::kPerIteration, "refining in rounds: step " + std::to_string(it.iteration) + ", cost " +
                                     std::to_string(it.cost) + ", gradnorm " + std::to_string(it.gradient_norm));
      return !stop;
    };
    const RtrSummary summary = MinimizeTrustRegion(objective, rtr, &X_a);
    // The refined block, an empty neighbour cache (the next loop's first update waits for every
    // neighbour's refined separators, not the values cached before the rounds) and a fresh
    // termination test: Relift at the same rank.
    agent.Relift(X_a);
    report.termination = stopped >= 2.0   ? "interrupted"
                         : stopped > 0.0 ? "time_limit"
                                         : RtrTerminationName(summary.termination);
    report.iterations = summary.iterations;
    report.tcg_iterations = summary.inner_iterations;
    report.exchanges = objective.exchanges();
    report.lifted_cost = summary.final_cost;
    report.gradnorm = summary.final_gradient_norm;
    report.robot_gradnorm = objective.last_gradient_norm();
  } catch (const std::runtime_error& e) {
    report.termination = std::string("link failed: ") + e.what();
    Log(LogLevel::kSummary, "refine: the team could not complete the rounds: " + std::string(e.what()));
  }
  report.seconds = SecondsSince(start);
  if (robot == 0)
    Log(LogLevel::kSummary, "refine: rtr in rounds, " + std::to_string(report.iterations) + " iterations, " +
                                std::to_string(report.tcg_iterations) + " tCG, " + report.termination);
  return report;
}

bool RoundsEndedTheRun(const RefineReport& report, const SolveOptions& options) {
  return report.termination == "gradient_tolerance" && !options.robust.enabled;
}

bool RefineThenLoop(TeamCollectives& team, Agent& agent, const SolveOptions& options,
                    const std::function<double()>& elapsed, const AgentLoopHooks& hooks, Transport& wire,
                    AgentLoopResult* loop, RefineReport* report, std::string* error) {
  const auto left = [&] { return options.time_limit - elapsed(); };
  *report = RefineProcessRobot(team, agent, options, *loop, left);
  const AgentLoopResult initialised = *loop;
  const std::string& how = report->termination;
  if (how == "not initialised" || how == "unsupported") {
    // Somebody's first loop ran out of time before the team met: the run ends with it.
    loop->team_ready = false;
    if (initialised.team_ready) loop->termination = TerminationReason::kTimeLimit;
    return true;
  }
  if (RoundsEndedTheRun(*report, options) || how == "interrupted" || how == "time_limit") {
    // Converged, or stopped by the team's agreed verdict: no loop after the rounds.
    loop->termination = how == "interrupted"  ? TerminationReason::kInterrupted
                        : how == "time_limit" ? TerminationReason::kTimeLimit
                                              : TerminationReason::kConverged;
    loop->end_time = wire.Now();
  } else {
    Transport* reopened = team.BeginLoop(agent, error);
    if (reopened == nullptr) return false;
    AgentLoopOptions rest = LoopOptionsFrom(options, agent.robot(), /*own_stop=*/true);
    rest.time_limit = std::max(left(), 1e-3);
    *loop = RunAgentLoop(agent, *reopened, rest, hooks);
    team.EndLoop(*loop);
    loop->start_time = initialised.start_time;  // the run's times span both loops
    if (initialised.ready_time) loop->ready_time = initialised.ready_time;
  }
  loop->team_ready = false;
  // The optimisation began with the rounds (or with the first loop's updates, if any).
  loop->first_update_time = initialised.first_update_time.value_or(initialised.end_time);
  return true;
}

}  // namespace asapp
