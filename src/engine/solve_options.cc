#include "asapp/engine/solve_options.h"

#include <algorithm>
#include <cmath>

namespace asapp {

std::string ExecutorName(ExecutorKind kind) {
  switch (kind) {
    case ExecutorKind::kSim:
      return "sim";
    case ExecutorKind::kThreads:
      return "threads";
    case ExecutorKind::kMpi:
      return "mpi";
    case ExecutorKind::kLcm:
      return "lcm";
  }
  return "unknown";
}

std::string StepRuleName(StepRule rule) {
  switch (rule) {
    case StepRule::kAuto:
      return "auto";
    case StepRule::kTheorem1:
      return "theorem1";
    case StepRule::kGiven:
      return "given";
  }
  return "unknown";
}

std::string ChordalSolverName(ChordalSolver solver) {
  switch (solver) {
    case ChordalSolver::kAuto:
      return "auto";
    case ChordalSolver::kKrylov:
      return "krylov";
    case ChordalSolver::kJacobi:
      break;
  }
  return "jacobi";
}

std::optional<ChordalSolver> ParseChordalSolver(const std::string& name) {
  for (ChordalSolver s : {ChordalSolver::kAuto, ChordalSolver::kKrylov, ChordalSolver::kJacobi})
    if (ChordalSolverName(s) == name) return s;
  return std::nullopt;
}

std::string TeamRefineName(TeamRefine refine) {
  switch (refine) {
    case TeamRefine::kAuto:
      return "auto";
    case TeamRefine::kRtr:
      return "rtr";
    case TeamRefine::kNone:
      break;
  }
  return "none";
}

std::optional<TeamRefine> ParseTeamRefine(const std::string& name) {
  for (TeamRefine r : {TeamRefine::kAuto, TeamRefine::kRtr, TeamRefine::kNone})
    if (TeamRefineName(r) == name) return r;
  return std::nullopt;
}

std::string GncStagesName(GncStages stages) {
  switch (stages) {
    case GncStages::kAuto:
      return "auto";
    case GncStages::kRounds:
      return "rounds";
    case GncStages::kLoop:
      break;
  }
  return "loop";
}

std::optional<GncStages> ParseGncStages(const std::string& name) {
  for (GncStages g : {GncStages::kAuto, GncStages::kRounds, GncStages::kLoop})
    if (GncStagesName(g) == name) return g;
  return std::nullopt;
}

bool SolveOptions::GncStagesInRounds() const {
  if (!robust.enabled || gnc_stages == GncStages::kLoop) return false;
  return RefineInRounds();
}

bool SolveOptions::RefineInRounds() const {
  if (refine == TeamRefine::kNone) return false;
  if (refine == TeamRefine::kRtr) return true;
  // auto: threads, mpi and lcm (over its lossy link with re-sends and bounded waits,
  // docs/REFINEMENT.md "Over LCM"); sim refines only when asked (its loop is the paper's).
  if (executor == ExecutorKind::kSim) return false;
  // auto: only where the rounds change nothing the user asked to study: no simulated network
  // (latency, loss, a straggler) and no clock or publication period of the asynchronous loop.
  return latency == 0.0 && drop_rate == 0.0 && straggle_robot < 0 && comm_period == 0.0 && Rate() == 0.0;
}

double SolveOptions::RefineGradTol() const { return robust.enabled ? 0.1 * LocalGradTol() : grad_tol; }

double SolveOptions::LocalGradTol() const { return grad_tol / std::sqrt(static_cast<double>(std::max(1, robots))); }

double DefaultRate(ExecutorKind executor) {
  // Virtual time needs a clock (the paper's 1000 Hz). Real-time executors update as fast as they
  // can: a clock only idles a core between updates. LCM too: what reaches the network is bounded
  // by --lcm-min-interval (a robot's separator sets leave at most every 0.5 ms, a newer set
  // replacing the held one), not by the update rate (docs/DEFAULTS.md "The rate").
  return executor == ExecutorKind::kSim ? 1000.0 : 0.0;
}

std::optional<ExecutorKind> ParseExecutor(const std::string& name) {
  for (ExecutorKind k : {ExecutorKind::kSim, ExecutorKind::kThreads, ExecutorKind::kMpi, ExecutorKind::kLcm})
    if (ExecutorName(k) == name) return k;
  return std::nullopt;
}

namespace {

bool Fail(std::string* error, const std::string& message) {
  if (error) *error = message;
  return false;
}

bool NonNegativeFinite(double v) { return std::isfinite(v) && v >= 0.0; }

}  // namespace

bool SolveOptions::IsValid(std::string* error) const {
  if (robots < 1) return Fail(error, "--robots must be at least 1, got " + std::to_string(robots));
  if (rank < 2) return Fail(error, "--rank must be at least the pose dimension, got " + std::to_string(rank));
  if (step && !(*step > 0.0 && std::isfinite(*step))) return Fail(error, "--step must be positive");
  if (rtr_iterations < 1) return Fail(error, "--rtr-iterations must be at least 1, got " + std::to_string(rtr_iterations));
  if (rate_hz && !NonNegativeFinite(*rate_hz)) return Fail(error, "--rate must be >= 0");
  if (executor == ExecutorKind::kSim && Rate() == 0.0)
    return Fail(error, "--rate 0 (as fast as possible) has no meaning in virtual time: give --rate > 0 with --transport sim");
  if (!NonNegativeFinite(comm_period)) return Fail(error, "--comm-period must be >= 0");
  if (!NonNegativeFinite(latency)) return Fail(error, "--latency must be >= 0");
  if (!(drop_rate >= 0.0 && drop_rate < 1.0))
    return Fail(error, "expected --drop-rate in [0, 1), found '" + std::to_string(drop_rate) + "'");
  if (!(time_limit > 0.0) || !std::isfinite(time_limit)) return Fail(error, "--time-limit must be > 0");
  if (!NonNegativeFinite(grad_tol)) return Fail(error, "--grad-tol must be >= 0");
  if (momentum && !safeguard)
    return Fail(error, "--accel momentum needs the safeguard (its restart compares local costs): drop --no-safeguard");
  if (chordal_solver == ChordalSolver::kKrylov && executor == ExecutorKind::kLcm)
    return Fail(error, "--chordal-solver krylov runs in rounds with team sums: sim, threads or mpi (lcm uses jacobi; "
                       "leave it at auto)");
  if (robust.enabled) {
    std::string why;
    if (!robust.IsValid(&why)) return Fail(error, "--robust gnc-tls: " + why);
  }
  if (gnc_stages == GncStages::kRounds && !GncStagesInRounds())
    return Fail(error, std::string("--gnc-stages rounds needs --robust gnc-tls and the team's rounds: ") +
                           "threads or mpi (with --refine auto or rtr and no simulated network), or sim or lcm with --refine rtr");
  if (gnc_calibrate && !GncStagesInRounds())
    return Fail(error, "--gnc-calibrate needs --robust gnc-tls with the stages in rounds (threads, mpi, or sim or lcm with --refine rtr)");
  if (gnc_calibrate && robust.threshold_sq > 0.0)
    return Fail(error, "--gnc-calibrate calibrates the default threshold: drop --gnc-threshold");
  if (refine_coarse_levels < 0 || refine_coarse_levels > 64)
    return Fail(error, "--refine-coarse must be in 0..64, got " + std::to_string(refine_coarse_levels));
  if (max_rank != 0 && max_rank < rank)
    return Fail(error, "--max-rank must be >= --rank (" + std::to_string(rank) + "), got " + std::to_string(max_rank));
  if (!(verify_eta_relative > 0.0) || !std::isfinite(verify_eta_relative)) return Fail(error, "--eta-rel must be > 0");
  if (convergence_checks < 1) return Fail(error, "convergence checks must be >= 1");
  if (!(status_period > 0.0)) return Fail(error, "status period must be > 0");
  if (!(trace_period > 0.0) || !std::isfinite(trace_period)) return Fail(error, "--trace-period must be > 0");
  if (f_star && !std::isfinite(*f_star)) return Fail(error, "--f-star must be finite");
  if (!(straggle_factor >= 1.0) || !std::isfinite(straggle_factor))
    return Fail(error, "--straggle K:F needs a factor F >= 1, got " + std::to_string(straggle_factor));
  if (straggle_robot >= robots) return Fail(error, "--straggle names robot " + std::to_string(straggle_robot) + " of a team of " + std::to_string(robots));
  if (robot >= robots) return Fail(error, "--robot " + std::to_string(robot) + " is not in a team of " + std::to_string(robots) + " (robots are 0.." + std::to_string(robots - 1) + ")");
  return true;
}

std::ostream& operator<<(std::ostream& os, const SolveOptions& o) {
  os << "transport " << ExecutorName(o.executor) << ", robots " << o.robots << ", rank " << o.rank << ", init "
     << InitMethodName(o.init) << ", step " << (o.step ? std::to_string(*o.step) : StepRuleName(o.step_rule))
     << (o.precondition ? ", preconditioned" : ", plain gradient") << (o.safeguard ? ", safeguarded" : "")
     << (o.local_solver == LocalSolver::kTrustRegion ? ", local RTR x" + std::to_string(o.rtr_iterations) : std::string()) << ", rate " << o.Rate() << " Hz" << (o.rate_hz ? "" : " (default)") << ", comm-period "
     << o.comm_period << " s, latency " << o.latency << " s" << (o.drop_rate > 0.0 ? ", drop-rate " + std::to_string(o.drop_rate) : std::string()) << ", time-limit " << o.time_limit << " s, grad-tol "
     << o.grad_tol << ", seed " << o.seed << (o.RefineInRounds() ? ", refined in rounds (rtr)" : "")
     << (o.verify ? ", verified (max rank " + std::to_string(o.MaxRank()) + ")" : std::string());
  return os;
}

}  // namespace asapp
