/// \file
/// Riemannian trust-region method (RTR) with a preconditioned truncated conjugate-gradient
/// (Steihaug-Toint) inner solver, for a smooth cost on a matrix manifold embedded in R^{r x N}
/// with the Frobenius metric, such as the lifted pose manifold (St(d, r) x R^r)^n of (P2).
///
/// References: P.-A. Absil, C. G. Baker, K. A. Gallivan, "Trust-region methods on Riemannian
/// manifolds", Found. Comput. Math. 7 (2007), Algorithm 1 (outer loop) and Algorithm 2 (tCG);
/// the preconditioned tCG with the trust region measured in the norm ||eta||_{P^{-1}} follows
/// Conn, Gould, Toint, "Trust-Region Methods" (2000), Section 7.5 (Steihaug-Toint), with the
/// recurrences for <eta, P^{-1} eta>, <eta, P^{-1} delta>, <delta, P^{-1} delta> given there.
///
/// Model at the current point X: m(eta) = f(X) + <g, eta> + 1/2 <eta, Hess f(X)[eta]>.
/// Step quality rho = (f(X) - f(Retr_X(eta))) / (m(0) - m(eta)), both regularised by
/// 1e3 eps max(1, |f|) so that round-off near convergence does not reject good steps.
/// Radius update: rho < 1/4 shrinks it by 4; rho > 3/4 with a step that reached the boundary
/// (or negative curvature) doubles it, up to max_radius. The step is accepted when
/// rho > acceptance_ratio.
///
/// Units: the stopping tests are scale-free. With a preconditioner P ~ Hess^{-1}, the squared
/// preconditioned gradient norm <g, P g> is about twice the decrease a Newton step would give,
/// so `relative_decrement_tolerance` bounds the relative suboptimality (f - f_min)/|f| left at
/// termination. The tCG forcing term measures the residual in the same norm, relative to
/// sqrt(|f|), and the radius is in the P^{-1} norm (sqrt of a cost), initialised from <g0, P g0>.
#ifndef ASAPP_SOLVER_RIEMANNIAN_TRUST_REGION_H_
#define ASAPP_SOLVER_RIEMANNIAN_TRUST_REGION_H_

#include <functional>
#include <iosfwd>
#include <limits>
#include <string>

#include "asapp/common/types.h"

namespace asapp {

/// A smooth cost on a matrix manifold, seen by RTR one iterate at a time.
///
/// Linearize(X) makes X the current point; HessianVectorProduct, Precondition, ProjectTangent and
/// Retract then refer to it until the next Linearize. Cost(X) may be called on trial points in
/// between and may cache work for a following Linearize of the same X.
class RiemannianObjective {
 public:
  virtual ~RiemannianObjective() = default;
  /// f(X) for a point X of the manifold.
  virtual double Cost(const Matrix& X) = 0;
  /// Makes X the current point; returns f(X) and writes the Riemannian gradient grad f(X).
  virtual double Linearize(const Matrix& X, Matrix* gradient) = 0;
  /// Hess f(X)[V] at the current point, for V tangent there (the result is tangent).
  virtual void HessianVectorProduct(const Matrix& V, Matrix* HV) = 0;
  /// P[V]: a symmetric positive definite approximation of Hess^{-1} on the tangent space applied
  /// to the tangent vector V (the result is tangent). Default: the identity.
  virtual void Precondition(const Matrix& V, Matrix* PV) { *PV = V; }
  /// Retr_X(V) at the current point.
  virtual void Retract(const Matrix& V, Matrix* X_new) = 0;
  /// The metric <A, B> of tangent vectors; every inner product and norm RTR takes goes through
  /// these two, so an objective whose vectors are spread over processes can sum its parts there
  /// (an all-reduce). Default: the Frobenius inner product of the whole matrices.
  virtual double Inner(const Matrix& A, const Matrix& B);
  /// sqrt(<A, A>). Default: the Frobenius norm.
  virtual double Norm(const Matrix& A);
  /// y = a x + b y for tangent vectors of the same shape (tCG's vector updates), so that an
  /// objective can spread them over its workers. Default: one loop over the whole matrices.
  virtual void Axpby(double a, const Matrix& x, double b, Matrix* y);
};

/// Why RTR stopped.
enum class RtrTerminationReason {
  kGradientTolerance,        ///< ||grad||_F <= gradient_tolerance.
  kDecrementTolerance,       ///< <g, P g> / 2 <= relative_decrement_tolerance * |f|.
  kStagnation,               ///< An accepted step decreased f by less than relative_decrease_tolerance |f|.
  kTrustRegionTooSmall,      ///< The radius fell below min_radius_ratio times its initial value.
  kMaxIterations,            ///< max_iterations outer iterations.
  kTimeLimit,                ///< time_limit_s wall-clock seconds.
  kUserStopped,              ///< The callback asked to stop.
  kNonFiniteCost,            ///< The cost or gradient became NaN/inf at the starting point.
};

/// Lower-case name of a termination reason, for reports and JSON ("gradient_tolerance", ...).
std::string RtrTerminationName(RtrTerminationReason reason);

/// How tCG ended its last inner solve.
enum class TcgStopReason {
  kResidualTolerance,   ///< The forcing condition ||r||_P <= ||r0||_P min(kappa, (||r0||_P/sqrt|f|)^theta).
  kNegativeCurvature,   ///< <delta, H delta> <= 0: moved to the boundary along delta.
  kTrustRegionBoundary, ///< The next iterate would leave the trust region: moved to the boundary.
  kMaxIterations,       ///< max_inner_iterations.
  kTimeLimit,           ///< RtrOptions::time_limit_s ran out inside tCG: the step so far is tried.
  kStopRequested,       ///< RtrOptions::tcg_stop said so: the step so far is tried.
};

/// What the progress callback sees after each outer iteration.
struct RtrIterationSummary {
  int iteration = 0;             ///< Outer iteration, 1-based.
  double cost = 0.0;             ///< f at the current (possibly just accepted) point.
  double gradient_norm = 0.0;    ///< ||grad f||_F at the current point.
  double radius = 0.0;           ///< Trust-region radius after the update.
  double rho = 0.0;              ///< Step quality of the trial step.
  bool accepted = false;         ///< Whether the trial step was accepted.
  int inner_iterations = 0;      ///< tCG iterations of this outer iteration.
  TcgStopReason tcg_stop = TcgStopReason::kResidualTolerance;  ///< How this tCG ended.
  double elapsed_s = 0.0;        ///< Wall-clock seconds since the solver started.
};

/// Options of RTR. Defaults suit a well-preconditioned problem solved to high accuracy.
struct RtrOptions {
  int max_iterations = 500;               ///< Outer iterations at most.
  int max_inner_iterations = 1000;        ///< tCG iterations per outer iteration at most.
  double gradient_tolerance = 0.0;        ///< Stop when ||grad||_F <= this (absolute; 0 disables).
  double relative_decrement_tolerance = 1e-14;  ///< Stop when <g,Pg>/2 <= this * |f| (see file comment).
  double relative_decrease_tolerance = 1e-15;   ///< Stop when an accepted step gains less than this * |f|.
  double initial_radius = 0.0;            ///< Delta_0 in the P^{-1} norm; 0: sqrt(<g0, P g0>).
  double max_radius_factor = 1e4;         ///< Delta_max = this * Delta_0.
  double min_radius_ratio = 1e-12;        ///< Stop when Delta < this * Delta_0.
  double acceptance_ratio = 0.1;          ///< rho' of Absil et al.: accept the step when rho > this.
  double tcg_kappa = 0.1;                 ///< tCG linear forcing factor kappa (0, 1).
  double tcg_theta = 1.0;                 ///< tCG superlinear exponent theta (1: quadratic).
  /// Wall-clock limit, seconds, looked at between outer iterations and at every tCG iteration
  /// (one inner solve can take longer than the whole budget on a hard graph). Solvers that run in
  /// lockstep across processes must leave it infinite and stop through the callback instead:
  /// their clocks differ.
  double time_limit_s = std::numeric_limits<double>::infinity();
  /// Called after every outer iteration; return false to stop (kUserStopped). May be empty.
  std::function<bool(const RtrIterationSummary&)> callback;
  /// Asked every tcg_stop_every tCG iterations; true ends the inner solve (kStopRequested) and
  /// the step so far is tried, so that a stop (Ctrl-C, an agreed limit) need not wait for a long
  /// inner solve; the callback then decides whether the method stops. Solvers in lockstep may
  /// make it a team decision: every robot asks at the same iterations. May be empty.
  std::function<bool()> tcg_stop;
  int tcg_stop_every = 50;

  /// True when every field is in range; otherwise false and, if `error` is set, the reason.
  bool IsValid(std::string* error) const;
};

/// Prints the options as `name = value` lines.
std::ostream& operator<<(std::ostream& os, const RtrOptions& options);

/// Result of one RTR run.
struct RtrSummary {
  RtrTerminationReason termination = RtrTerminationReason::kMaxIterations;  ///< Why it stopped.
  int iterations = 0;             ///< Outer iterations done.
  int accepted_steps = 0;         ///< Of which accepted.
  int inner_iterations = 0;       ///< tCG iterations in total.
  int hessian_products = 0;       ///< Hessian-vector products in total.
  double initial_cost = 0.0;      ///< f(X0).
  double final_cost = 0.0;        ///< f at the returned point.
  double initial_gradient_norm = 0.0;  ///< ||grad f(X0)||_F.
  double final_gradient_norm = 0.0;    ///< ||grad f||_F at the returned point.
  double final_decrement = 0.0;   ///< <g, P g>/2 at the returned point (when computed, else -1).
  double seconds = 0.0;           ///< Wall-clock time.

  /// One line: termination, iterations, cost and gradient norm.
  std::string BriefReport() const;
  /// Several lines with every field.
  std::string FullReport() const;
};

/// Runs RTR from X (a point of the manifold), leaving the final iterate in X; the objective is
/// linearized at that final iterate on return (its gradient is `*gradient` when not null).
/// Options must be valid (checked).
RtrSummary MinimizeTrustRegion(RiemannianObjective& objective, const RtrOptions& options, Matrix* X,
                               Matrix* gradient = nullptr);

}  // namespace asapp

#endif  // ASAPP_SOLVER_RIEMANNIAN_TRUST_REGION_H_
