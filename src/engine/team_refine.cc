// The team's trust-region refinement in rounds (see engine/team_refine.h).
#include "engine/team_refine.h"

#include <algorithm>
#include <thread>

#include "asapp/solver/riemannian_trust_region.h"
#include "asapp/solver/team_objective.h"
#include "engine/executors_internal.h"
#include "engine/team_gnc_rounds.h"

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
  // With the GNC stages in the rounds, kConverged means they are done as well.
  return outcome && !(options.robust.enabled && !options.GncStagesInRounds() && *outcome == TerminationReason::kConverged);
}

void ReportRobustStages(const SolveOptions& options, SolveResult* result) {
  if (result->robust.method == "none") return;
  result->robust.stages_in = options.GncStagesInRounds() ? "rounds" : "loop";
  result->robust.calibrated = result->refine.gnc_calibrated;
  result->robust.calibrated_threshold_sq = result->refine.gnc_calibrated_threshold_sq;
  result->robust.calibration_advised = result->refine.gnc_calibration_advised;
}

std::unique_ptr<TeamObjective> MakeTeamObjective(Team& team, std::vector<RobotView>* views, std::string* message) {
  std::vector<const LocalProblem*> problems;
  views->clear();
  for (int a = 0; a < team.size(); ++a) {
    problems.push_back(&team.agent(a).problem());
    views->push_back(team.agent(a).problem_view());  // robust runs: the edges at their weights
  }
  std::vector<const RobotView*> pointers;
  for (const RobotView& v : *views) pointers.push_back(&v);
  auto objective = std::make_unique<TeamObjective>(problems, pointers);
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
  RefineReport& report = result->refine;
  report.method = "rtr";
  report.coarse_levels = options.refine_coarse_levels;
  std::uint64_t exchanges_before = 0;     // of the objectives before the current one
  const TeamObjective* rounds = nullptr;  // the current one
  const std::function<double()> clock = [&] {
    return round_clock(exchanges_before + (rounds ? rounds->traffic().exchanges : 0));
  };
  const double start = clock();
  if (!(options.time_limit - start > 0.0)) return TerminationReason::kTimeLimit;  // the start used it all
  // Robust runs with their GNC stages in rounds (engine/team_gnc_rounds.h): each robot's stage
  // tests after every accepted step from the first, the plain stage included (it ends by the
  // stages' relative rule, not at the rounds' tolerance: kitti_00 with 10% planted, at a 1% rule,
  // 7,608 -> 4,907 tCG; on the ten clean graphs every robot settles there and the rounds go on
  // unchanged, with the same tCG counts).
  std::optional<GncRounds> gnc;
  if (options.GncStagesInRounds()) gnc.emplace(team);
  bool tangent = false;
  std::optional<TerminationReason> stop;
  std::vector<RobotView> views;
  double next_trace = start, next_progress = start;
  int tcg_so_far = 0;
  RtrSummary summary;
  for (;;) {
    std::string message;
    const std::unique_ptr<TeamObjective> owned = MakeTeamObjective(team, &views, &message);
    if (!owned) {
      report.termination = "factorization failed: " + message;
      return std::nullopt;  // the asynchronous loop still runs on the agents' own factors
    }
    TeamObjective& objective = *owned;
    rounds = &objective;
    objective.UseCoarseLevel(options.refine_coarse_levels);
    if (tangent) objective.UseTangentPreconditioner();
    Matrix X = GatherTeamVector(team, objective, team.rank());
    const bool stages = gnc && gnc->open();
    bool reweighed = false;
    if (stages) {
      Matrix g;
      objective.Linearize(X, &g);
      // Each robot's first look at its new stage (it cannot end there); a robot in the middle of
      // its stage may pass its test now (the neighbours' new weights moved nothing it measures).
      reweighed = gnc->Pass(objective, clock());
    }

    RtrOptions rtr = RefineRtrOptions(options);
    // Wall-clock bound on threads; sim's time is virtual, checked between steps (the callback).
    if (options.executor != ExecutorKind::kSim) rtr.time_limit_s = options.time_limit - clock();
    // Ctrl-C inside a long inner solve (the time limit is the solver's own, time_limit_s).
    if (interrupt != nullptr) rtr.tcg_stop = [interrupt] { return interrupt->load(); };
    int capped_in_a_row = 0;
    // MinimizeTrustRegion updates X in place: each accepted iterate goes to the agents (a stop
    // anywhere keeps it) and, every trace period, to the trace and progress, evaluated like the
    // loop's samples.
    rtr.callback = [&](const RtrIterationSummary& it) {
      tcg_so_far += it.inner_iterations;
      if (it.accepted) ScatterTeamVector(X, objective, team);
      // Two steps in a row whose tCG ran out of iterations: the data-matrix blocks precondition
      // badly here; switch to the exact Hessian blocks (docs/REFINEMENT.md).
      capped_in_a_row = it.inner_iterations >= rtr.max_inner_iterations ? capped_in_a_row + 1 : 0;
      if (capped_in_a_row >= kCappedStepsBeforeTangent && !objective.using_tangent_preconditioner()) {
        objective.UseTangentPreconditioner();
        tangent = true;
        report.tangent_from_iteration = report.iterations + it.iteration + 1;
      }
      const double now = clock();
      if (now >= next_trace) {
        const TraceSample s = team.Evaluate(team.Snapshot(), now, 0);
        result->trace.push_back(s);
        if (progress && options.progress_period > 0.0 && now >= next_progress) {
          SolveProgress p = MakeProgress(team, s);
          p.refine_iteration = report.iterations + it.iteration;
          p.refine_tcg = tcg_so_far;
          if (gnc) {  // the problem the rounds solve now (the plain one until a robot reweighs)
            p.weighted_cost = it.cost;
            p.weighted_gradnorm = it.gradient_norm;
          }
          progress(p);
          next_progress = now + options.progress_period;
        }
        next_trace = now + options.trace_period;
      }
      if (interrupt != nullptr && interrupt->load()) stop = TerminationReason::kInterrupted;
      if (!stop && now >= options.time_limit) stop = TerminationReason::kTimeLimit;  // sim: virtual time
      if (!stop && stages && it.accepted && gnc->Pass(objective, now)) reweighed = true;
      return !stop.has_value() && !reweighed;
    };
    if (!reweighed) {
      summary = MinimizeTrustRegion(objective, rtr, &X);
      ScatterTeamVector(X, objective, team);
      report.iterations += summary.iterations;
      report.tcg_iterations += summary.inner_iterations;
    }
    exchanges_before += objective.traffic().exchanges;
    rounds = nullptr;
    const TeamTraffic& traffic = objective.traffic();
    for (int a = 0; a < team.size(); ++a) {
      const auto k = static_cast<std::size_t>(a);
      team.agent(a).CountRoundTraffic(traffic.messages_sent[k], traffic.bytes_sent[k]);
    }
    if (stop || reweighed) {
      if (stop) break;
      continue;
    }
    // Converged, or as far as the arithmetic goes (a step gains nothing, the radius collapsed):
    // the robots' stages that are due end here.
    if (!RoundsEndedAtRest(summary.termination) || !gnc) break;
    if (gnc->open()) {
      Matrix g;
      objective.Linearize(X, &g);
      if (gnc->Settle(objective, clock())) continue;  // new weights: a new objective
      if (gnc->open()) break;                          // nothing moved: the loop takes what is left
    }
    // Every robot settled at this point. At the default threshold, once: the threshold the kept
    // residuals call for; --gnc-calibrate restarts there, without it the value is only a hint.
    if (options.robust.threshold_sq == 0.0 && gnc->Recalibrate(clock(), /*restart=*/options.gnc_calibrate)) continue;
    break;
  }
  team.ExchangeSeparatorsOnce(clock());
  if (gnc) {
    gnc->stats().Fill(&report);
  }
  report.termination = RtrTerminationName(summary.termination);
  report.exchanges = exchanges_before;
  report.seconds = clock() - start;
  report.lifted_cost = summary.final_cost;
  report.gradnorm = summary.final_gradient_norm;
  if (stop) return stop;
  const bool stages_done = !gnc || !gnc->open();
  if (summary.termination == RtrTerminationReason::kGradientTolerance && stages_done) return TerminationReason::kConverged;
  if (clock() >= options.time_limit) return TerminationReason::kTimeLimit;
  return std::nullopt;
}

}  // namespace asapp
