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
#include "engine/process_gnc_rounds.h"
#include "engine/team_refine.h"
#include "engine/verification_steps.h"

namespace asapp {
namespace {

// The rounds' outcome: whether the team met (every robot initialised and factorized), whether
// the link failed (a peer went silent past the link's timeout: lcm), and how the rounds ended
// (as RefineInRounds': a stop or convergence, nullopt when the loop should go on).
struct RoundsOutcome {
  bool met = false;
  bool link_failed = false;
  std::optional<TerminationReason> end;
};

// A robust run's sample in rounds at X_a: the plain problem's team cost and gradnorm (as the
// in-process rounds' trace: one exchange and two sums) and the robots' GNC stage, rejections and
// settled count (one sum). Every robot calls it at once.
void SampleRobust(RobotObjective& plain, const Agent& agent, int robots, const Matrix& X_a, SolveProgress* sample) {
  Matrix g;
  sample->lifted_cost = plain.Linearize(X_a, &g);
  sample->gradnorm = plain.Norm(g);
  const RobustWeights& w = agent.robust();
  Matrix gnc = Matrix::Zero(robots, 3);
  gnc.row(agent.robot()) << w.stage(), static_cast<double>(w.rejected_owned()), w.settled() ? 1.0 : 0.0;
  plain.TeamSum(&gnc);
  sample->gnc_stage = static_cast<int>(gnc.col(0).maxCoeff());
  sample->gnc_rejected = static_cast<int>(gnc.col(1).sum());
  sample->gnc_settled = static_cast<int>(gnc.col(2).sum());
}

RoundsOutcome RunRounds(TeamCollectives& team, Agent& agent, const PoseGraph& own_graph, const SolveOptions& options,
                        const AgentLoopResult& loop, const std::function<double()>& seconds_left, RefineReport* out) {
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
    // Robust runs with their GNC stages in rounds (engine/process_gnc_rounds.h): every robot's
    // stage test after every accepted step, and a new objective whenever weights changed.
    std::optional<ProcessGncRounds> gnc;
    std::optional<LocalProblem> plain_problem;  // the unweighted problem, for the team's samples
    std::optional<RobotObjective> plain;
    if (options.GncStagesInRounds() && agent.robust().enabled()) {
      gnc.emplace(agent, own_graph, options.robots, *link);
      plain_problem.emplace(agent.view());
      plain.emplace(*plain_problem, agent.view(), options.robots, *link);
    }
    double stopped = 0.0;  // the team's verdict: 1 time limit, 2 interrupted (the larger wins)
    int tcg_so_far = 0;
    SolveProgress plain_sample;  // robust runs: the plain problem at the last accepted iterate
    bool have_plain_sample = false;
    bool failed = false;
    RtrSummary summary;
    for (bool first = true;; first = false) {
      // Every robot initialised and factorized, or nobody refines (one team maximum).
      const RobotView view = agent.problem_view();  // robust runs: the edges at their weights
      RobotObjective objective(agent.problem(), view, options.robots, *link);
      std::string why;
      const bool ok = loop.team_ready && objective.Setup(agent.options().step.precond_delta_relative, &why);
      if (link->Max(ok ? 0.0 : 1.0) > 0.0) {
        report.termination = !loop.team_ready ? "not initialised" : "factorization failed";
        if (!why.empty()) Log(LogLevel::kSummary, "refine: robot " + std::to_string(robot) + ": " + why);
        if (first) return outcome;
        failed = true;  // after a reweigh (weights are floored: a bug): the loop takes over
        break;
      }
      outcome.met = true;
      objective.UseCoarseLevel(options.refine_coarse_levels);
      Matrix X_a;
      agent.CopyState(&X_a);
      const bool stages = gnc && gnc->Open();
      have_plain_sample = false;  // new weights: the GNC counters of the first sample are new
      bool reweighed = false;
      if (stages) {
        Matrix g;
        objective.Linearize(X_a, &g);
        reweighed = gnc->Pass(objective);  // each robot's first look at its new stage
      }
      RtrOptions rtr = RefineRtrOptions(options);  // no wall-clock limit: only agreed stops
      const auto verdict = [&] { return objective.TeamMax(team.Interrupted() ? 2.0 : seconds_left() <= 0.0 ? 1.0 : 0.0); };
      // Inside a long inner solve too: every rank asks at the same tCG iterations (lockstep), so
      // the team maximum pairs up; the step so far is then tried and the callback agrees again.
      rtr.tcg_stop = [&] { return verdict() > 0.0; };
      rtr.callback = [&](const RtrIterationSummary& it) {
        stopped = verdict();
        tcg_so_far += it.inner_iterations;
        SolveProgress sample;  // team numbers: the same on every robot
        sample.lifted_cost = it.cost;
        sample.gradnorm = it.gradient_norm;
        sample.refine_iteration = report.iterations + it.iteration;
        sample.refine_tcg = tcg_so_far;
        if (gnc) {
          // X_a moves only on accepted steps (a team decision): the plain numbers are measured
          // there, once, and reused after a rejected step.
          if (it.accepted || !have_plain_sample) SampleRobust(*plain, agent, options.robots, X_a, &plain_sample);
          have_plain_sample = true;
          sample.lifted_cost = plain_sample.lifted_cost;
          sample.gradnorm = plain_sample.gradnorm;
          sample.gnc_stage = plain_sample.gnc_stage;
          sample.gnc_rejected = plain_sample.gnc_rejected;
          sample.gnc_settled = plain_sample.gnc_settled;
          sample.weighted_cost = it.cost;  // the plain problem until some robot reweighs
          sample.weighted_gradnorm = it.gradient_norm;
        }
        team.RoundSample(sample);
        if (stopped <= 0.0 && stages && it.accepted) {
          agent.SetState(X_a);  // the stage test measures the agent's own poses
          reweighed = gnc->Pass(objective);
        }
        return stopped <= 0.0 && !reweighed;
      };
      if (!reweighed) {
        summary = MinimizeTrustRegion(objective, rtr, &X_a);
        agent.SetState(X_a);
        report.iterations += summary.iterations;
        report.tcg_iterations += summary.inner_iterations;
      }
      report.exchanges += objective.exchanges();
      report.lifted_cost = summary.final_cost;
      report.gradnorm = summary.final_gradient_norm;
      report.robot_gradnorm = objective.last_gradient_norm();
      if (stopped > 0.0) break;
      if (reweighed) continue;
      // Converged, or as far as the arithmetic goes: the robots' stages that are due end here
      // (as in engine/team_refine.cc).
      if (!RoundsEndedAtRest(summary.termination) || !gnc) break;
      if (gnc->Open()) {
        Matrix g;
        objective.Linearize(X_a, &g);
        if (gnc->Settle(objective)) continue;  // new weights: a new objective
        if (gnc->Open()) break;                // nothing moved: the loop takes what is left
      }
      if (options.robust.threshold_sq == 0.0) {
        Matrix g;
        objective.Linearize(X_a, &g);  // the neighbours' values at the final iterate
        if (gnc->Recalibrate(objective, /*restart=*/options.gnc_calibrate)) continue;
      }
      break;
    }
    // The refined block, an empty neighbour cache (the next loop's first update waits for every
    // neighbour's refined separators, not the values cached before the rounds) and a fresh
    // termination test: Relift at the same rank.
    Matrix X_a;
    agent.CopyState(&X_a);
    agent.Relift(X_a);
    const bool stages_done = !gnc || !gnc->Open();
    if (report.termination.empty())
      report.termination = stopped >= 2.0   ? "interrupted"
                           : stopped > 0.0 ? "time_limit"
                                           : RtrTerminationName(summary.termination);
    if (stopped >= 2.0) outcome.end = TerminationReason::kInterrupted;
    else if (stopped > 0.0) outcome.end = TerminationReason::kTimeLimit;
    else if (!failed && summary.termination == RtrTerminationReason::kGradientTolerance && stages_done)
      outcome.end = TerminationReason::kConverged;
    if (gnc) {
      gnc->stats().Fill(&report);
    }
  } catch (const std::runtime_error& e) {
    outcome.link_failed = true;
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

bool RefineThenLoop(TeamCollectives& team, Agent& agent, const PoseGraph& own_graph, const SolveOptions& options,
                    const std::function<double()>& elapsed, const AgentLoopHooks& hooks, Transport& wire,
                    AgentLoopResult* loop, RefineReport* report, std::string* error) {
  const auto left = [&] { return options.time_limit - elapsed(); };
  *report = RefineReport{};
  const RoundsOutcome rounds = RunRounds(team, agent, own_graph, options, *loop, left, report);
  const AgentLoopResult initialised = *loop;
  if (!rounds.met && !rounds.link_failed) {
    // Somebody's first loop ran out of time before the team met: the run ends with it. (A link
    // that failed, e.g. a robot that restarted and met nobody in the rounds, goes on in the loop.)
    loop->team_ready = false;
    if (initialised.team_ready) loop->termination = TerminationReason::kTimeLimit;
    return true;
  }
  // A team whose end lives in the loop (lcm, TeamCollectives::ClosesInLoop) still runs one after
  // converged rounds; it starts converged, so it ends after its linger.
  const bool closing_loop = team.ClosesInLoop() && rounds.end == TerminationReason::kConverged;
  if (RoundsEndTheRun(rounds.end, options) && !closing_loop) {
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
