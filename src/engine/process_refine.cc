// The team refinement in rounds in a process executor (see engine/process_refine.h).
#include "engine/process_refine.h"

#include <algorithm>
#include <chrono>
#include <optional>
#include <stdexcept>

#include "asapp/common/logging.h"
#include "asapp/solver/riemannian_trust_region.h"
#include "asapp/solver/robot_objective.h"
#include "asapp/engine/robot_driver.h"
#include "engine/team_refine.h"
#include "engine/verification_steps.h"

namespace asapp {
namespace {

// The rounds' outcome: whether the team met (every robot initialised and factorized) and how the
// rounds ended (as RefineInRounds': a stop or convergence, nullopt when the loop should go on).
struct RoundsOutcome {
  bool met = false;
  std::optional<TerminationReason> end;
};

RoundsOutcome RunRounds(TeamCollectives& team, Agent& agent, const SolveOptions& options, const AgentLoopResult& loop,
                        const std::function<double()>& seconds_left, RefineReport* out) {
  RoundsOutcome outcome;
  RefineReport& report = *out;
  report.method = "rtr";
  report.coarse_levels = options.refine_coarse_levels;
  const auto start = std::chrono::steady_clock::now();
  const int robot = agent.robot();
  std::unique_ptr<CertificateLink> link = team.OpenCertificateLink(agent);
  if (!link) {
    report.termination = "unsupported";
    return outcome;
  }
  try {
    // Every robot initialised and factorized, or nobody refines (one team maximum).
    RobotObjective objective(agent.problem(), agent.view(), options.robots, *link);
    std::string why;
    const bool ok = loop.team_ready && objective.Setup(agent.options().step.precond_delta_relative, &why);
    if (link->Max(ok ? 0.0 : 1.0) > 0.0) {
      report.termination = loop.team_ready ? "factorization failed" : "not initialised";
      if (!why.empty()) Log(LogLevel::kSummary, "refine: robot " + std::to_string(robot) + ": " + why);
      return outcome;
    }
    outcome.met = true;
    objective.UseCoarseLevel(options.refine_coarse_levels);
    Matrix X_a;
    agent.CopyState(&X_a);
    RtrOptions rtr = RefineRtrOptions(options);  // no wall-clock limit: only agreed stops
    double stopped = 0.0;  // the team's verdict: 1 time limit, 2 interrupted (the larger wins)
    const auto verdict = [&] { return objective.TeamMax(team.Interrupted() ? 2.0 : seconds_left() <= 0.0 ? 1.0 : 0.0); };
    // Inside a long inner solve too: every rank asks at the same tCG iterations (lockstep), so
    // the team maximum pairs up; the step so far is then tried and the callback agrees again.
    rtr.tcg_stop = [&] { return verdict() > 0.0; };
    int tcg_so_far = 0;
    rtr.callback = [&](const RtrIterationSummary& it) {
      stopped = verdict();
      tcg_so_far += it.inner_iterations;
      SolveProgress sample;  // team numbers: the same on every robot
      sample.lifted_cost = it.cost;
      sample.gradnorm = it.gradient_norm;
      sample.refine_iteration = it.iteration;
      sample.refine_tcg = tcg_so_far;
      team.RoundSample(sample);
      return stopped <= 0.0;
    };
    const RtrSummary summary = MinimizeTrustRegion(objective, rtr, &X_a);
    // The refined block, an empty neighbour cache (the next loop's first update waits for every
    // neighbour's refined separators, not the values cached before the rounds) and a fresh
    // termination test: Relift at the same rank.
    agent.Relift(X_a);
    report.termination = stopped >= 2.0   ? "interrupted"
                         : stopped > 0.0 ? "time_limit"
                                         : RtrTerminationName(summary.termination);
    if (stopped >= 2.0) outcome.end = TerminationReason::kInterrupted;
    else if (stopped > 0.0) outcome.end = TerminationReason::kTimeLimit;
    else if (summary.termination == RtrTerminationReason::kGradientTolerance) outcome.end = TerminationReason::kConverged;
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
  return outcome;
}

}  // namespace

bool RefineThenLoop(TeamCollectives& team, Agent& agent, const SolveOptions& options,
                    const std::function<double()>& elapsed, const AgentLoopHooks& hooks, Transport& wire,
                    AgentLoopResult* loop, RefineReport* report, std::string* error) {
  const auto left = [&] { return options.time_limit - elapsed(); };
  *report = RefineReport{};
  const RoundsOutcome rounds = RunRounds(team, agent, options, *loop, left, report);
  const AgentLoopResult initialised = *loop;
  if (!rounds.met) {
    // Somebody's first loop ran out of time before the team met: the run ends with it.
    loop->team_ready = false;
    if (initialised.team_ready) loop->termination = TerminationReason::kTimeLimit;
    return true;
  }
  if (RoundsEndTheRun(rounds.end, options)) {
    // Converged, or stopped by the team's agreed verdict: no loop after the rounds.
    loop->termination = *rounds.end;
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
