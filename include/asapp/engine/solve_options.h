/// \file
/// SolveOptions: everything `asapp solve` can set (docs/INTERFACES.md "asapp solve options"), with the
/// same defaults, shared by every executor.
#ifndef ASAPP_ENGINE_SOLVE_OPTIONS_H_
#define ASAPP_ENGINE_SOLVE_OPTIONS_H_

#include <cstdint>
#include <optional>
#include <ostream>
#include <string>

#include "asapp/agent/agent.h"

namespace asapp {

/// Which executor runs the team.
enum class ExecutorKind {
  kSim,      ///< one thread, virtual time, deterministic for a seed
  kThreads,  ///< one thread per robot, real clocks (default)
  kMpi,      ///< one robot per MPI rank
  kLcm,      ///< one robot per process over LCM
};

/// "sim", "threads", "mpi", "lcm"; and back (nullopt for an unknown name).
std::string ExecutorName(ExecutorKind kind);
std::optional<ExecutorKind> ParseExecutor(const std::string& name);

/// How the step is chosen when no number is given (`--step auto|theorem1`).
enum class StepRule {
  kAuto,      ///< the default: preconditioned and safeguarded, kDefaultPreconditionedStep (see ChooseStep)
  kTheorem1,  ///< the delay-dependent bound of the paper's Theorem 1 (eq. (15)), agent/step_size.h
  kGiven,     ///< a number (--step X); only in results
};
/// "auto", "theorem1", "given".
std::string StepRuleName(StepRule rule);

/// The default step of preconditioned, safeguarded updates: 1/L for the preconditioned L = 2
/// (docs/DEFAULTS.md "The step" has the runs that chose it).
constexpr double kDefaultPreconditionedStep = 0.5;

/// The Poisson clock rate an executor uses when --rate is not given: 1000 Hz in virtual time (sim
/// needs a clock; the paper's rate), as fast as possible (0) on threads, MPI and LCM (see the
/// comment in solve_options.cc).
double DefaultRate(ExecutorKind executor);

/// How the team solves the chordal relaxation of --init chordal (docs/DESIGN.md "Initialisation").
enum class ChordalSolver {
  kAuto,    ///< krylov on sim, threads and mpi, jacobi on lcm
  kKrylov,  ///< conjugate gradients with a block-Jacobi preconditioner, in rounds (sim, threads)
  kJacobi,  ///< asynchronous block Jacobi steps (every executor; the only one on mpi and lcm)
};
/// "auto", "krylov", "jacobi"; and back (nullopt for an unknown name).
std::string ChordalSolverName(ChordalSolver solver);
std::optional<ChordalSolver> ParseChordalSolver(const std::string& name);

/// Whether the team refines its start by trust-region steps in synchronous rounds before (and
/// instead of, once converged) the asynchronous loop (docs/REFINEMENT.md).
enum class TeamRefine {
  kAuto,  ///< rtr on threads and mpi (see RefineInRounds), none elsewhere
  kRtr,   ///< Riemannian trust region over the team (solver/team_objective.h); threads, sim and mpi
  kNone,  ///< straight to the asynchronous loop (the paper's ASAPP)
};
/// "auto", "rtr", "none"; and back (nullopt for an unknown name).
std::string TeamRefineName(TeamRefine refine);
std::optional<TeamRefine> ParseTeamRefine(const std::string& name);

/// Where a robust run's GNC stages solve their weighted problems between the robots' stage ends
/// (docs/DESIGN.md "GNC stages in rounds").
enum class GncStages {
  kAuto,    ///< rounds where the team refines in rounds in one process (threads; sim with --refine rtr), else loop
  kRounds,  ///< the team's trust-region rounds (engine/team_gnc_rounds.h); threads and sim
  kLoop,    ///< the asynchronous loop's first-order updates (every executor)
};
/// "auto", "rounds", "loop"; and back (nullopt for an unknown name).
std::string GncStagesName(GncStages stages);
std::optional<GncStages> ParseGncStages(const std::string& name);

/// Options of one distributed solve.
struct SolveOptions {
  ExecutorKind executor = ExecutorKind::kThreads;  ///< --transport
  int robots = 5;                 ///< --robots: team size
  int rank = 5;                   ///< --rank: relaxation rank r >= d
  InitMethod init = InitMethod::kChordal;  ///< --init (kWarmStart with --initial)
  ChordalSolver chordal_solver = ChordalSolver::kAuto;  ///< --chordal-solver
  TeamRefine refine = TeamRefine::kAuto;  ///< --refine
  /// --refine-coarse: hat functions of the refinement's coarse preconditioner (each robot's rigid
  /// motion and piecewise-linear bends along its poses; TeamObjective::UseCoarseLevel; capped so
  /// that the team's coarse dimension stays near 512); 0: block Jacobi alone.
  int refine_coarse_levels = 16;
  /// The refinement in force: rtr when auto on threads or mpi (any team size: a team of one
  /// runs the trust region on its whole graph; no simulated network or clock), else as given;
  /// never on lcm.
  bool RefineInRounds() const;
  /// The rounds' gradient tolerance: --grad-tol, or, in robust runs (whose loop goes on to its
  /// GNC stages from the refined point), a tenth of every robot's local tolerance, so the loop's
  /// plain stage and termination test pass at once instead of grinding first-order steps.
  double RefineGradTol() const;
  std::optional<double> step;     ///< --step X; nullopt = step_rule
  StepRule step_rule = StepRule::kAuto;  ///< --step auto|theorem1 when no number is given
  bool precondition = true;       ///< false with --no-precond
  bool safeguard = true;          ///< false with --no-safeguard: the paper's plain constant step
  bool momentum = false;          ///< --accel momentum (needs the safeguard): see solver/local_gradient_step.h
  LocalSolver local_solver = LocalSolver::kGradient;  ///< --local-solver gradient|rtr: update rule per tick
  int rtr_iterations = 10;        ///< --rtr-iterations: RTR outer iterations per tick (rtr only, >= 1)
  std::optional<double> rate_hz;  ///< --rate: Poisson clock rate, 0 = as fast as possible (not sim); nullopt = DefaultRate
  /// The rate in force: rate_hz, or DefaultRate(executor) when it is not set.
  double Rate() const { return rate_hz ? *rate_hz : DefaultRate(executor); }
  double comm_period = 0.0;       ///< --comm-period: seconds between publications; 0 = every update
  double latency = 0.0;           ///< --latency: added in-flight latency, seconds
  double drop_rate = 0.0;         ///< --drop-rate: injected loss of received messages, in [0, 1), every executor
  double time_limit = 60.0;       ///< --time-limit: seconds (virtual seconds for sim)
  std::uint64_t max_updates = 0;  ///< --max-updates: per-robot update limit, 0 = none
  /// --grad-tol: the team's (global) gradnorm to reach. Each robot tests its own local gradnorm
  /// against LocalGradTol() = grad_tol / sqrt(robots): the global gradient's squared norm is the
  /// sum of the robots' squared local ones (each robot's block, at the neighbours' values), so
  /// every robot below it means the team is below grad_tol (docs/DESIGN.md "Termination").
  double grad_tol = 1e-3;
  double LocalGradTol() const;
  int convergence_checks = 3;     ///< consecutive passing termination checks
  double status_period = 0.02;    ///< seconds between status records (termination checks)
  std::optional<double> f_star;   ///< --f-star: reference optimum for gaps
  double trace_period = 0.05;     ///< --trace-period: seconds between trace samples
  std::uint64_t seed = 1;         ///< --seed: Poisson clocks, lift
  double progress_period = 1.0;   ///< seconds between progress reports (0 = none)
  int robot = -1;                 ///< --robot K: this process's robot (lcm; mpi takes it from the rank)
  std::string robot_graph;        ///< --robot-graph FILE: only this robot's part (mpi, lcm), symbol keys
  int straggle_robot = -1;        ///< --straggle K:F: robot K's updates are slowed ...
  double straggle_factor = 1.0;   ///< ... by the factor F >= 1 (tests, benchmarks)
  /// --robust gnc-tls (enabled), --gnc-threshold, --gnc-mu-factor, --robust-odometry: the robots'
  /// asynchronous GNC-TLS (agent/robust_weights.h), on every executor.
  RobustOptions robust;
  GncStages gnc_stages = GncStages::kAuto;  ///< --gnc-stages
  /// --gnc-calibrate: with the stages in rounds and the default threshold, a second GNC at a
  /// threshold calibrated to the kept residuals when the first run's are far below it
  /// (engine/team_gnc_rounds.h GncRounds::Recalibrate).
  bool gnc_calibrate = false;
  /// Robust, and the GNC stages run in the rounds (auto: wherever RefineInRounds on threads, mpi
  /// or sim; lcm has no rounds yet).
  bool GncStagesInRounds() const;
  /// --verify: after the solve the team computes its own certificate (solver/team_certificate.h)
  /// and, at a saddle, climbs the staircase up to --max-rank (engine/team_verify.h). sim and
  /// threads for now.
  bool verify = false;
  int max_rank = 0;                  ///< --max-rank: highest rank of the staircase (0: --rank + 2)
  double verify_eta_relative = 1e-6; ///< --eta-rel: eta = this * max_i Q_ii (as `asapp certify`)
  /// The staircase's top rank in force: max_rank, or rank + 2 when it is 0.
  int MaxRank() const { return max_rank > 0 ? max_rank : rank + 2; }

  /// False with a reason when a value is out of range or a combination is unsupported.
  bool IsValid(std::string* error) const;
};
std::ostream& operator<<(std::ostream& os, const SolveOptions& o);

}  // namespace asapp

#endif  // ASAPP_ENGINE_SOLVE_OPTIONS_H_
