/// \file
/// Outlier-robust pose-graph optimization: truncated least squares by graduated non-convexity
/// (GNC-TLS, Yang, Antonante, Tzoumas, Carlone, RA-L 2020), each weighted problem solved and
/// certified by the certifying solver (solver/certifying_solver.h). The primitives (residual,
/// threshold rule, weight update, mu schedule) are in solver/tls_weights.h; docs/DESIGN.md
/// "Outlier rejection (GNC-TLS)" explains the method and the default threshold.
///
/// SolveRobustCertified:
///  1. Solve and certify the plain problem (every weight 1; chordal start or `initial`). If every
///     robust edge's r2 is at most cbar2 there, stop: the solution is in the quadratic part of the
///     TLS cost everywhere, every weight is 1 (the clean-graph case costs one certified solve).
///  2. mu = mu0 = cbar2 / (2 max r2 - cbar2) over the robust edges.
///  3. Weights w_e = TlsWeight(r2_e, cbar2, mu) for robust edges, 1 for trusted ones (odometry,
///     unless robust_odometry). Solve and certify the weighted problem (kappa and tau of each edge
///     times w_e), warm-started from the previous solution. If the weights used were binary (within
///     weight_tolerance), stop; else mu <- mu_factor mu, recompute r2 at the new solution, go to 3.
///
/// Rank cap (cap_intermediate_rank, off by default). A problem with outliers (stage 0 on a
/// corrupted graph, early weighted stages) is often not tight: the staircase climbs to max_rank
/// without a certificate, which on sphere2500 with 10% planted outliers took 48 and 64 s of the
/// run's 171 s (stages 0 and 1). With the cap every solve stops at certify.initial_rank, which
/// from the [T; 0] start is a local solve at rank d plus one certificate test, and a solve that is
/// final (steps 1 or 3 stop) without a certificate is repeated with the full staircase from where
/// it stopped. That run took 29 s but rejected 449 edges for 245 planted (CSAIL: 28 for 13,
/// manhattan: 324 for 195): local solutions of the early stages mislead the reweighting, as the
/// paper's use of global solvers at every stage suggests. Hence the default: every stage climbs.

/// Calibration of the default threshold (calibrate_threshold, off by default: `asapp certify
/// --gnc-calibrate`). The chi-square rule assumes information matrices that match the noise; many
/// public graphs' are far more pessimistic (at their certified optima the 99th percentile of the
/// loop closures' r2 is 0.39 on intel, 1.1 on CSAIL and kitti_00, 0.002 on parking-garage, against
/// 13 for the model), and with a threshold that far above the residuals GNC can end in a wrong
/// basin: intel with 10% planted outliers kept 3 of them and ended 95 deg off at the default 40.9,
/// although the right answer has the lower TLS cost; at 2.5, 10, 15 or 20 it rejects exactly the
/// planted 79 (but at 15.44 it keeps 1 and loses 2 inliers: the outcome is erratic in that range,
/// while 2.5-10.3 were exact). So after a run at the default rule that converged, cbar2_cal =
/// calibration_factor (10) x the calibration_quantile (0.99) quantile of r2 over the robust edges
/// it kept (at least calibration_min_edges of them); when cbar2_cal is below half the default (and
/// above calibration_floor of it: noise-free data have every r2 ~ 0), GNC runs once more from the
/// start at cbar2_cal (from pass 1's estimate when pass 1 ended with its plain solve, which then is
/// pass 2's plain solve too); a pass-2 result that does not converge in the time left is dropped,
/// with a message, for pass 1's. The factor leaves room: the largest clean r2 is at most 7.6x the
/// 99th percentile on the ten benchmark graphs (parking-garage; 1.0-3.3x on the others), and a
/// calibrated graph's 10 x q99 (2D: 133) is above the default (16-51), so the rule only lowers
/// thresholds, and only where the data are far inside the model. It needs a mostly right pass 1:
/// kept outliers above 1% of the kept edges put q99 on an outlier and the rule does not fire
/// (measured on an 80-pose survey with 10x-100x conservative weights: whenever the default kept an
/// outlier there, the rule stayed off). An explicit threshold_sq is never changed. Why it is not
/// the default: a threshold that low can make TLS itself disagree with the truth where a true
/// closure strains trusted odometry. kitti_00 with 10% and 20% planted (3 seeds) kept every
/// planted edge out either way but, calibrated (8.3), also dropped its closure from the last pose
/// to the first in every run: keeping it raises the other edges' cost by ~28 > 8.3, so TLS prefers rejecting it
/// (at the default 34.3 it stays: exact). Measured (`asapp bench outliers`, certify-gnc, 3 seeds):
/// intel 10% exact 3 of 3 (default: 0 of 3), 20% 2 of 3, 30% and 50% still off by 5-25 edges;
/// kitti_00 one inlier lost in each run at 10% and 20% (inlier gap 0.3-1.0 of f*), at 50% 1, 0 and
/// 10 inliers lost (seeds 1-3).
///
/// The weighted problem. An edge with w_e below weight_tolerance is left out, unless leaving it out
/// would split the measurement graph: then the fewest such edges are kept (a spanning forest over
/// the components, edges in input order) with their full information. Each kept one is then a cut
/// edge, which the optimum meets exactly whatever its weight (one side moves rigidly), so its weight
/// only affects conditioning, and 1 conditions best; its residual is 0 at the solution and the next
/// update gives it weight 1 again, as it should: nothing else constrains that relative pose.
///
/// What "certified" means here: the final weighted problem (fixed weights) was solved to a
/// certified global optimum. TLS itself is not certified; GNC is a heuristic for it.
#ifndef ASAPP_SOLVER_GNC_H_
#define ASAPP_SOLVER_GNC_H_

#include <cstddef>
#include <functional>
#include <iosfwd>
#include <map>
#include <string>
#include <vector>

#include "asapp/graph/pose_graph.h"
#include "asapp/solver/certifying_solver.h"
#include "asapp/solver/tls_weights.h"

namespace asapp {

/// What the stage callback sees: one weighted solve.
struct GncStage {
  int stage = 0;                ///< 0 for the plain solve, then 1, 2, ... (a final re-solve repeats its stage)
  int pass = 1;                 ///< 1 at the first threshold, 2 at the calibrated one (file comment).
  double mu = 0.0;              ///< mu of the weights of this solve (0 for stage 0).
  int max_rank = 0;             ///< Staircase rank cap of this solve.
  CertifyTerminationReason termination = CertifyTerminationReason::kCertified;  ///< The solver's.
  double weight_sum = 0.0;      ///< Sum of the weights of this solve.
  std::size_t rejected = 0;     ///< Robust edges with weight < 0.5 in this solve.
  std::size_t bridges = 0;      ///< Weight-0 edges kept to keep the graph connected.
  bool certified = false;       ///< The weighted problem's certificate.
  double f_star = 0.0;          ///< Weighted cost at the solution.
  double max_ratio = 0.0;       ///< max over robust edges of r2 / cbar2 at the solution.
  double seconds = 0.0;         ///< Seconds of this solve.
};

/// Options of GNC-TLS (file comment; tls_weights.h for the formulas).
struct GncOptions {
  /// cbar2, the squared-residual threshold of TLS; 0: DefaultTlsThresholdSq(d, confidence, m) with
  /// m the number of robust edges (the family-wise chi-square rule, tls_weights.h).
  double threshold_sq = 0.0;
  /// Probability that a graph of inliers only keeps every robust edge, under the default threshold.
  double confidence = 0.99;
  double mu_factor = 1.4;         ///< mu grows by this factor per stage (> 1).
  int max_stages = 100;           ///< Weighted solves after the plain one, at most.
  double weight_tolerance = 1e-4; ///< "Binary": every weight within this of 0 or 1; smaller weights count as 0.
  bool robust_odometry = false;   ///< Also reweight odometry edges (else they keep weight 1).
  /// Stop every solve at the initial rank and give only a final one the full staircase (file
  /// comment): faster on outlier-heavy graphs, but worse (measured there); off by default.
  bool cap_intermediate_rank = false;
  /// Calibrate the default threshold to the accepted residuals (file comment, "Calibration").
  bool calibrate_threshold = false;
  double calibration_factor = 10.0;    ///< cbar2_cal = this x the quantile below.
  double calibration_quantile = 0.99;  ///< Quantile of r2 over the robust edges kept by pass 1, in (0, 1].
  std::size_t calibration_min_edges = 20;  ///< Fewer kept robust edges: no calibration.
  /// No calibration to below this share of the default (noise-free data: every r2 ~ 0).
  double calibration_floor = 1e-4;
  /// Called after every solve (may be empty).
  std::function<void(const GncStage&)> stage_callback;

  /// True when every field is in range; otherwise false and the reason.
  bool IsValid(std::string* error) const;
  /// The threshold used for dimension d and `robust_edges` robust edges: threshold_sq, or the
  /// default rule when it is 0.
  double ThresholdSq(int d, std::size_t robust_edges) const;
};

/// Prints the options as `name = value` lines.
std::ostream& operator<<(std::ostream& os, const GncOptions& options);

/// Why GNC stopped.
enum class GncTermination {
  kConverged,      ///< The weights of the last solve were binary (or every residual was already below cbar2).
  kMaxStages,      ///< max_stages weighted solves without binary weights.
  kTimeLimit,      ///< The certifying options' time limit, counted over all stages, ran out.
  kUserStopped,    ///< The certifying solver's progress callback asked to stop.
  kSolverFailed,   ///< A weighted solve failed to start (see message); poses are the last good ones.
};

/// Lower-case name ("converged", "max_stages", "time_limit", "user_stopped", "solver_failed").
std::string GncTerminationName(GncTermination termination);

/// Result of SolveRobustCertified. Per-edge vectors are in the graph's edge order.
struct GncResult {
  GncTermination termination = GncTermination::kSolverFailed;  ///< Why it stopped.
  bool converged = false;            ///< termination == kConverged.
  Poses poses;                       ///< Final estimate (the last weighted solve), pose 0 at identity.
  std::vector<double> weights;       ///< Weights of the final weighted problem.
  std::vector<double> residuals_sq;  ///< r2 of every edge at `poses`.
  std::vector<bool> inliers;         ///< weight >= 0.5 (trusted edges always).
  std::vector<bool> trusted;         ///< Weight fixed at 1 (odometry unless robust_odometry).
  std::size_t edges_rejected = 0;    ///< Edges that are not inliers.
  std::size_t bridges = 0;           ///< Weight-0 edges kept in the final problem for connectivity.
  int stages = 0;                    ///< Certified solves done, the plain one included.
  double threshold_sq = 0.0;         ///< cbar2 of the returned run.
  double threshold_sq_default = 0.0; ///< cbar2 of pass 1 (the option, or the chi-square rule).
  /// cbar2_cal computed after pass 1 (0: not computed: an explicit threshold_sq, a pass 1 that
  /// did not converge, or too few kept edges); computed with or without calibrate_threshold.
  double calibrated_threshold_sq = 0.0;
  /// The calibration rule fires: cbar2_cal within [calibration_floor, 0.5) x the default (with
  /// calibrate_threshold pass 2 ran; without it this is a hint that the information looks
  /// more conservative than the noise).
  bool calibration_advised = false;
  bool calibrated = false;           ///< The result is pass 2's, at calibrated_threshold_sq.
  double mu_initial = 0.0;           ///< mu0 (0 when stage 0 already had every residual below cbar2).
  double mu_final = 0.0;             ///< mu of the final weights (0 likewise).
  double tls_cost = 0.0;             ///< sum of r2 over trusted edges + sum of min(r2, cbar2) over the others.
  CertifySummary final_solve;        ///< The certifying solver on the final weighted problem.
  std::vector<GncStage> history;     ///< One entry per solve.
  double solve_seconds = 0.0;        ///< Seconds inside the certifying solver, all stages.
  std::map<std::string, double> solve_stages;  ///< The certifying solver's stage seconds, summed over solves.
  double seconds = 0.0;              ///< Total seconds.
  std::string message;               ///< Details of a failure, or why a calibrated run was not used; else empty.
};

/// The weighted problem of `weights` over n poses (file comment): kappa and tau scaled by the
/// weight, edges below `drop_below` left out unless needed for connectivity (kept at weight 1; their
/// edge indices go to `bridges` when non-null). Returns the measurements in edge order.
Measurements WeightedMeasurements(std::size_t n, const Measurements& ms, const std::vector<double>& weights,
                                  double drop_below, std::vector<std::size_t>* bridges = nullptr);

/// cbar2_cal of `result` (file comment, "Calibration"): factor x the `quantile` quantile of
/// residuals_sq over its kept robust edges; 0 when fewer than min_edges were kept.
double CalibratedThresholdSq(const GncResult& result, double factor, double quantile, std::size_t min_edges);
/// The same rule on the kept robust edges' r2 themselves (the team's pooled residuals,
/// engine/team_gnc_rounds.h): factor x their `quantile` quantile; 0 when fewer than min_edges.
double CalibratedThresholdSq(std::vector<double> kept_r2, double factor, double quantile, std::size_t min_edges);
/// Whether the calibration rule fires (file comment): cbar2_cal computed (> 0), at least
/// calibration_floor and below half of `threshold_sq`, the threshold the run used.
bool CalibrationAdvised(double calibrated_threshold_sq, double threshold_sq, const GncOptions& options);

/// GNC-TLS over `graph` (file comment). Options must be valid (checked); certify.time_limit_s
/// bounds the whole run; certify.callback sees every stage's RTR iterations.
GncResult SolveRobustCertified(const PoseGraph& graph, const GncOptions& gnc, const CertifyOptions& certify,
                               const Poses* initial = nullptr);

}  // namespace asapp

#endif  // ASAPP_SOLVER_GNC_H_
