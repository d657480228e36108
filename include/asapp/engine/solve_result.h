/// \file
/// SolveResult: what a distributed solve reports (docs/INTERFACES.md "Outputs of solve").
#ifndef ASAPP_ENGINE_SOLVE_RESULT_H_
#define ASAPP_ENGINE_SOLVE_RESULT_H_

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "asapp/agent/step_size.h"
#include "asapp/engine/solve_options.h"
#include "asapp/geometry/pose.h"
#include "asapp/geometry/rounding.h"

namespace asapp {

/// Why a solve ended.
enum class TerminationReason {
  kConverged,       ///< distributed convergence test passed on every robot
  kTimeLimit,       ///< --time-limit reached
  kIterationLimit,  ///< --max-updates reached by every robot
  kInterrupted,     ///< stop requested (Ctrl-C)
  kFailed,          ///< setup failed or the iterate diverged (see message)
};
/// "converged", "time_limit", "iteration_limit", "interrupted", "failed".
std::string TerminationName(TerminationReason reason);

/// One sample of the global metrics (trace.csv row).
struct TraceSample {
  double time_s = 0.0;         ///< Since the first update (virtual seconds for sim).
  std::uint64_t updates = 0;   ///< Team updates so far.
  double lifted_cost = 0.0;    ///< tr(X Q X^T).
  double gradnorm = 0.0;       ///< Global Riemannian gradient norm at X.
};

/// One robot's record of a run: summary.json "robots" (the counters) and what a team gathers at
/// its end (termination and times). The one per-robot type: the process executors send it as
/// EncodeRobotReport's numbers (engine/robot_report_codec.h), whatever the wire.
struct RobotReport {
  std::uint64_t updates = 0, messages_sent = 0, messages_received = 0, messages_rejected = 0;
  std::uint64_t bytes_sent = 0, bytes_received = 0, init_messages_sent = 0;
  double staleness_updates_median = 0, staleness_updates_p99 = 0;
  double staleness_s_median = 0, staleness_s_p99 = 0;
  double final_local_gradnorm = 0;
  TerminationReason termination = TerminationReason::kConverged;  ///< This robot's loop outcome.
  double seconds_factorize = 0;     ///< Its local factorisation.
  /// Its loop on the team's clock (process executors; 0 / unset in process-local runs).
  double start_time = 0, end_time = 0;
  std::optional<double> ready_time;         ///< End of its initialisation.
  std::optional<double> first_update_time;  ///< Its first update.
  std::uint64_t own_poses = 0;              ///< Poses it owns.
  /// --robust gnc-tls: its GNC stage at the end, whether its weights were final (0 / 1), its
  /// local problem rebuilds for new weights and their seconds, and the cbar2 it used.
  std::uint64_t gnc_stage = 0, gnc_settled = 1, gnc_refactorizations = 0;
  double gnc_refactorize_seconds = 0, gnc_threshold_sq = 0;
};

/// What the team refinement in rounds did (SolveOptions::refine; empty `method` when it did not run).
struct RefineReport {
  std::string method;            ///< "rtr", or empty: no refinement.
  std::string termination;       ///< RTR's termination name (e.g. "gradient_tolerance").
  int iterations = 0;            ///< Outer trust-region iterations.
  int tcg_iterations = 0;        ///< Inner (tCG) iterations: one separator exchange each.
  int tangent_from_iteration = 0;  ///< First iteration preconditioned by the tangent Hessian blocks (0: none).
  int coarse_levels = 0;         ///< Levels of the coarse preconditioner level (0: block Jacobi alone).
  std::uint64_t exchanges = 0;   ///< Rounds of separator exchange in all.
  double seconds = 0.0;          ///< Wall-clock time it took.
  double lifted_cost = 0.0;      ///< At its end.
  double gradnorm = 0.0;         ///< Global gradnorm at its end.
  /// Process executors: this robot's own block of the gradient at its end (its local gradnorm).
  double robot_gradnorm = std::numeric_limits<double>::quiet_NaN();
  /// Robust runs with the GNC stages in rounds (engine/team_gnc_rounds.h): passes of the robots'
  /// stage tests, and those after which some robot's weights changed (each rebuilds the rounds'
  /// objective).
  int gnc_passes = 0;
  int gnc_reweighs = 0;
  /// The calibration rule's threshold from the kept residuals (0: not computed; computed with
  /// --gnc-calibrate or at the default threshold), whether the rule fired, and whether the robots
  /// ran their GNC again at it (--gnc-calibrate; engine/team_gnc_rounds.h).
  double gnc_calibrated_threshold_sq = 0.0;
  bool gnc_calibration_advised = false;
  bool gnc_calibrated = false;
};

/// What the robots' asynchronous GNC-TLS did (--robust gnc-tls; `method` "none" otherwise).
/// Per-edge vectors are in the graph's edge order; each weight is its owner's.
struct RobustReport {
  std::string method = "none";     ///< "none" or "gnc-tls".
  double threshold_sq = 0.0;       ///< cbar2 the robots used.
  std::vector<double> weights;     ///< Final weight of every edge (1 for trusted ones).
  std::vector<int> owners;         ///< Robot that set it (private: its robot; shared: the lower id).
  std::vector<double> residuals_sq;  ///< r2 at the final poses (solver/tls_weights.h EdgeResidualSq).
  std::vector<bool> inliers;       ///< weight >= 0.5.
  std::size_t edges_rejected = 0;  ///< Edges that are not inliers.
  /// Connected pieces of the graph of the inliers (1 when the rejections left it connected; more:
  /// the rejected edges were the only links between pieces, whose relative placement then rests
  /// on the floored weights alone).
  std::size_t kept_components = 1;
  int stages = 0;                  ///< Most GNC stages of any robot (0: every robot stayed at the plain weights).
  /// What solved the stages' weighted problems: "rounds" or "loop" (SolveOptions::gnc_stages).
  std::string stages_in = "loop";
  /// --gnc-calibrate: the result is the second run at calibrated_threshold_sq (0: not computed;
  /// with the stages in rounds it is computed at the default threshold without the flag too), and
  /// whether the calibration rule fired (without the flag: the hint).
  bool calibrated = false;
  double calibrated_threshold_sq = 0.0;
  bool calibration_advised = false;
  bool settled = false;            ///< Every robot's weights were final at the end.
  /// Shared edges whose non-owning end held a weight other than the owner's at the end (in-process
  /// runs check the owner rule; 0 when every published weight arrived).
  std::size_t shared_weight_mismatches = 0;
  std::uint64_t refactorizations = 0;  ///< Local problems rebuilt for new weights, all robots.
  double refactorize_seconds = 0.0;    ///< ... and their seconds, summed over robots.
};

/// One verification of the team (--verify) at one rank of the staircase.
struct VerificationStep {
  int rank = 0;
  bool converged = false, certified = false;
  double lambda_min = 0.0, residual = 0.0;
  int iterations = 0;
  std::uint64_t exchanges = 0, messages = 0, bytes = 0, reductions = 0;
  double seconds = 0.0;
  double escape_step = 0.0;   ///< alpha of the escape to the next rank (0: none).
  double escape_cost = 0.0;   ///< Lifted cost right after it.
};

/// What the team's own verification did (--verify; `enabled` false otherwise).
struct VerificationReport {
  bool enabled = false;
  bool certified = false;      ///< The last step's certificate: lambda_min >= -eta.
  double lambda_min = 0.0;     ///< Of the last step.
  double eta = 0.0, eta_relative = 0.0;
  int initial_rank = 0, final_rank = 0;
  bool weighted = false;       ///< --robust: the certificate of the problem at the final weights.
  /// certified, max_rank_reached, escape_failed, eigensolver_failed, time_limit, interrupted,
  /// not_converged (the solve stopped before its termination test passed; nothing to verify at).
  std::string termination;
  std::vector<VerificationStep> steps;
  double seconds = 0.0;        ///< All verification steps and escapes (not the runs between).
  std::uint64_t exchanges = 0, messages = 0, bytes = 0, reductions = 0;  ///< Summed over steps.
};

/// Everything a solve produced.
struct SolveResult {
  TerminationReason termination = TerminationReason::kFailed;
  std::string message;                 ///< Details on failure.
  Matrix X;                            ///< Final lifted iterate, r x (d+1)n, global order.
  Poses poses;                         ///< Rounded SE(d) estimate (robot 0's frame).
  RoundingMethod rounding = RoundingMethod::kAnchor;  ///< The candidate `poses` came from.
  /// Every rounding tried and the cost of its poses (the cheapest is `poses`).
  std::vector<std::pair<RoundingMethod, double>> rounding_candidates;
  double lifted_cost = 0.0, gradnorm = 0.0, cost = 0.0;
  double initial_lifted_cost = 0.0;    ///< At the initial estimate (after initialisation).
  double initial_gradnorm = 0.0;
  double step = 0.0;                   ///< Step used.
  StepRule step_rule = StepRule::kGiven;  ///< How `step` was chosen.
  StepSizeInputs step_inputs;          ///< Its inputs (when auto).
  double seconds_init = 0.0, seconds_factorize = 0.0, seconds_optimize = 0.0;
  double wall_seconds_optimize = 0.0;  ///< Wall-clock time of the optimisation (differs in sim).
  double rate_hz = 0.0;                ///< Achieved per-robot updates per second.
  std::uint64_t total_updates = 0;
  std::uint64_t init_messages = 0;     ///< Messages sent during initialisation, all robots.
  int init_rounds = 0;                 ///< Rounds of the spanning-tree initialisation.
  RefineReport refine;                 ///< The team refinement in rounds, if any.
  VerificationReport verification;     ///< The team's own certificate and staircase (--verify).
  RobustReport robust;                 ///< The asynchronous GNC-TLS, if any (cost, lifted_cost and
                                       ///< gradnorm are then those of the final weighted problem).
  std::vector<TraceSample> trace;
  std::vector<RobotReport> robots;
  std::string executor;                ///< Which executor produced it.
  std::string init;                    ///< Initialisation used.
};

/// Progress report handed to a callback during a run; return false to stop.
struct SolveProgress {
  double time_s = 0.0;
  std::uint64_t updates = 0;
  double lifted_cost = 0.0;
  double gradnorm = 0.0;
  int robots_done = 0;
  int refine_iteration = 0;  ///< During a team refinement in rounds: its trust-region step (else 0).
  int refine_tcg = 0;        ///< ... and the tCG iterations (rounds) so far.
  int gnc_stage = -1;        ///< Robust runs: the most advanced robot's GNC stage (else -1).
  int gnc_rejected = 0;      ///< ... and the edges the robots reject now.
  int gnc_settled = 0;       ///< ... and the robots whose weights are final.
  /// GNC stages in rounds: the team's weighted objective (the current weights) and its gradnorm
  /// at the step; lifted_cost and gradnorm above stay the plain problem's. Negative otherwise.
  double weighted_cost = -1.0;
  double weighted_gradnorm = -1.0;
};

}  // namespace asapp

#endif  // ASAPP_ENGINE_SOLVE_RESULT_H_
