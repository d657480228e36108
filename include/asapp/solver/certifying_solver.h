/// \file
/// The centralized certifiably correct solver of pose-graph optimization (`asapp certify`):
/// chordal initialization, the Riemannian staircase on (P2) with RTR, the certificate test,
/// rounding to SE(d), and a suboptimality bound: the SE-Sync algorithm (Rosen, Carlone, Bandeira,
/// Leonard, IJRR 2019) in asapp's explicit-translation form X = [Y_1 p_1 ... Y_n p_n].
///
/// Staircase (Boumal, "A Riemannian low-rank method for optimization over semidefinite matrices
/// with block-diagonal constraints", 2015): at rank r, RTR (riemannian_trust_region.h) brings X
/// to a first-order critical point; CertificateVerifier tests S(X) = Q - Lambda(X) >= -eta I
/// (certificate.h). If it passes, X is globally optimal for the SDP relaxation; otherwise its
/// eigenvector v (eigenvalue lambda < -eta) gives the escape direction [0; v^T] from the saddle
/// [X; 0] at rank r + 1, along which f(alpha) = f(X) + lambda alpha^2 + O(alpha^3). A
/// backtracking line search on alpha (from alpha_0 = escape_initial_step / max_k ||v_{Y_k}||, halved
/// until f decreases by at least half of -lambda alpha^2) gives the next starting point, up to
/// max_rank.
///
/// Storage: the chordal start lifted to rank r0 is [T; 0] (zero rows below the d x (d+1)n matrix
/// T of the poses), and RTR iterates started there keep those rows exactly zero (the gradient,
/// Hessian and preconditioner of tr(X Q X^T) map matrices with zero rows to matrices with the same
/// zero rows). The solver therefore stores only the rows that can be non-zero: d plus one per
/// escape, never more than the nominal rank r. This is the same computation at a fraction of the
/// cost; `final_rank` reports the nominal staircase rank r.
///
/// Suboptimality bound. Let X be the final iterate, critical (X S = 0, up to the gradient
/// tolerance) with S(X) >= 0 (up to eta). For every Z feasible for the SDP relaxation of (P1)
/// (Z >= 0, (d+1)n square, the rotation part of each diagonal block equal to I_d), which includes
/// Z = T^T T for every SE(d) estimate T:
///   tr(Q Z) = tr(S Z) + tr(Lambda Z) >= tr(Lambda Z) = sum_k tr(Lambda_k) = tr(Lambda),
/// because S >= 0, Z >= 0 and Lambda only touches the rotation diagonal blocks, where Z is I_d. And
///   tr(Lambda) = sum_k tr(Y_k^T (X Q)_{Y_k}) = tr(X Q X^T) - sum_k p_k^T (X Q)_{p_k} = f(X),
/// since (X Q)_{p_k} = 0 (the p part of the gradient 2 X Q vanishes at a critical point). So the
/// lifted cost f_relax = f(X) <= f_SDP <= f* <= f(rounded), and
///   suboptimality_bound = f(rounded) - f_relax >= f(rounded) - f* >= 0
/// (clamped at 0: at the optimum the two costs agree to round-off, which can make it negative).
/// With the tolerances the first inequality holds up to eta tr(Z) and the second up to the final
/// gradient norm.
/// When X has rank d (exact relaxation) rounding returns the optimum and the bound is ~0.
///
/// Scale of eta. eta is relative to max_i Q_ii, but in this explicit-translation form the lower
/// bound loses |lambda_min| tr(Z) to a tolerated negative eigenvalue, and tr(Z) = d n + sum_k
/// ||p_k||^2 grows with the square of the map's extent. On a 4,541-pose road graph (max Q_ii 1.2e6,
/// eta 1.2, tr(Z) ~ 4e8) a weighted GNC stage stopped at a rank-6 point with lambda_min = -0.019 and
/// f = 68,582 where the optimum of the same problem is 87: "certified" by eta alone. So a negative
/// lambda_min must also satisfy |lambda_min| ||X||_F^2 <= saddle_cost_relative |f(X)| (||X||_F^2 =
/// tr(X^T X) estimates tr(Z)); at the certified optima of the ten benchmark graphs that ratio is at
/// most 2.4e-7 (tinyGrid3D; below 1.5e-7 on the others), in that stage it was ~300.
#ifndef ASAPP_SOLVER_CERTIFYING_SOLVER_H_
#define ASAPP_SOLVER_CERTIFYING_SOLVER_H_

#include <functional>
#include <iosfwd>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "asapp/geometry/pose.h"
#include "asapp/graph/measurement.h"
#include "asapp/graph/pose_graph.h"
#include "asapp/solver/certificate.h"
#include "asapp/solver/lifted_objective.h"
#include "asapp/solver/riemannian_trust_region.h"

namespace asapp {

/// Why the certifying solver stopped. Only kCertified means a certified global optimum.
enum class CertifyTerminationReason {
  kCertified,              ///< lambda_min(S) >= -eta at a critical point: globally optimal.
  kMaxRankReached,         ///< Still a saddle (lambda_min < -eta, or the scale test) at max_rank.
  kEscapeFailed,           ///< The line search along the negative-curvature direction found no decrease.
  kEigensolverFailed,      ///< lambda_min(S) could not be computed (see message).
  kInitializationFailed,   ///< The chordal initialization failed numerically (see message).
  kNotConverged,           ///< RTR stopped (max_iterations, non-finite cost) before a critical point.
  kTimeLimit,              ///< time_limit_s reached before certification.
  kUserStopped,            ///< The progress callback asked to stop.
};

/// Lower-case name ("certified", "max_rank_reached", ...), as written to summary.json.
std::string CertifyTerminationName(CertifyTerminationReason reason);

/// What the progress callback sees: one RTR iteration at one staircase rank.
struct CertifyProgress {
  int rank = 0;                 ///< Nominal staircase rank.
  RtrIterationSummary rtr;      ///< The RTR iteration just done.
  double elapsed_s = 0.0;       ///< Seconds since the solver started.
};

/// RTR defaults of the certifying solver: a tight decrement tolerance, so that f* is accurate to
/// ~1e-10 relative and the certificate sees an accurate critical point.
RtrOptions DefaultCertifyRtrOptions();

/// Options of the certifying solver.
struct CertifyOptions {
  int initial_rank = 5;   ///< r0 of the staircase (>= d).
  int max_rank = 10;      ///< Highest rank tried (>= initial_rank).
  /// RTR at each rank; the solver sets its time limit, and its callback when `callback` is set.
  RtrOptions rtr = DefaultCertifyRtrOptions();
  CertificateOptions certificate;        ///< The certificate test (eta, Lanczos).
  /// A negative lambda_min that passes -eta still counts as a saddle (escape, or no certificate at
  /// max_rank) when |lambda_min| ||X||_F^2 > saddle_cost_relative |f(X)|: the curvature tolerated
  /// would then weaken the lower bound f_relax by more than that share of the cost (file comment,
  /// "Scale of eta"). 0 turns the test off.
  double saddle_cost_relative = 1e-5;
  LiftedObjectiveOptions objective;      ///< Preconditioner of RTR.
  double escape_initial_step = 1.0;      ///< alpha_0 times max_k ||v_{Y_k}|| (see file comment).
  int escape_max_halvings = 40;          ///< Halvings of alpha before the escape fails.
  bool polish = true;                    ///< After escapes (rank > d), refine the rounded poses by RTR at rank d; kept if cheaper.
  double time_limit_s = std::numeric_limits<double>::infinity();  ///< Wall-clock limit, seconds.
  /// Called after each RTR iteration; return false to stop (kUserStopped). May be empty.
  std::function<bool(const CertifyProgress&)> callback;

  /// True when every field is in range for dimension d; otherwise false and the reason.
  bool IsValid(int d, std::string* error) const;
};

/// Prints the options as `name = value` lines (nested options prefixed).
std::ostream& operator<<(std::ostream& os, const CertifyOptions& options);

/// One rank of the staircase.
struct StaircaseStep {
  int rank = 0;                   ///< Nominal rank r.
  int stored_rows = 0;            ///< Rows of the stored iterate (see file comment).
  RtrSummary rtr;                 ///< RTR at this rank.
  CertificateResult certificate;  ///< The test at the RTR result (eigenvector dropped).
  double escape_step = 0.0;       ///< alpha of the escape to the next rank (0: none).
  double escape_cost = 0.0;       ///< f after the escape step.
};

/// Result of the certifying solver.
struct CertifySummary {
  CertifyTerminationReason termination = CertifyTerminationReason::kEigensolverFailed;  ///< Why it stopped.
  bool certified = false;          ///< termination == kCertified.
  int dim = 0;                     ///< d.
  std::size_t num_poses = 0;       ///< n.
  std::size_t num_measurements = 0;  ///< m.
  double f_star = 0.0;             ///< MLE cost of `poses` (the certified optimum when certified).
  double rounded_cost = 0.0;       ///< MLE cost right after rounding (before polishing).
  double lifted_cost = 0.0;        ///< f_relax = tr(X Q X^T) at the final iterate.
  double lambda_min = 0.0;         ///< Minimum eigenvalue of S at the final iterate (NaN if unknown).
  double eta = 0.0;                ///< Certificate tolerance used.
  double eta_relative = 0.0;       ///< eta / max_i Q_ii.
  double suboptimality_bound = 0.0;  ///< max(0, f_star - lifted_cost) (see file comment); NaN if not certified.
  double gradient_norm = 0.0;      ///< ||grad f(X)||_F at the final iterate.
  int initial_rank = 0;            ///< r0.
  int final_rank = 0;              ///< Nominal staircase rank at the end.
  double initial_cost = 0.0;       ///< MLE cost of the initial estimate.
  std::string initialization;      ///< "chordal" or "given".
  double preconditioner_delta = 0.0;  ///< delta of Q + delta I.
  std::string preconditioner;      ///< PreconditionerName of the RTR preconditioner.
  int factorizations = 0;          ///< Cholesky factorizations of preconditioners (Q + delta I, tangent Hessians).
  std::vector<StaircaseStep> staircase;  ///< One entry per rank tried.
  std::map<std::string, double> stages;  ///< Seconds of build, init, optimise, verify, round.
  double seconds = 0.0;            ///< Total wall-clock seconds of the solver.
  Poses poses;                     ///< The rounded (and polished) SE(d) estimate, pose 0 at identity.
  Matrix X;                        ///< The final lifted iterate (stored rows only).
  std::string message;             ///< Details of a failure, empty otherwise.

  /// One line: certified or not, f*, lambda_min, rank, seconds.
  std::string BriefReport() const;
  /// Several lines: problem, each staircase rank, result, bound, stage times.
  std::string FullReport() const;
};

/// Solves and certifies the pose-graph problem of `ms` over n poses in dimension d. Starts from
/// `initial` (n poses) when given, else from the chordal initialization. Options must be valid
/// (checked). Numerical failures are reported in the summary, never thrown.
CertifySummary SolveCertified(int d, std::size_t n, const Measurements& ms, const CertifyOptions& options,
                              const Poses* initial = nullptr);

/// SolveCertified on all measurements of `graph`.
CertifySummary SolveCertified(const PoseGraph& graph, const CertifyOptions& options, const Poses* initial = nullptr);

}  // namespace asapp

#endif  // ASAPP_SOLVER_CERTIFYING_SOLVER_H_
