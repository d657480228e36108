/// \file
/// LocalGradientStepper: one robot's ASAPP update (paper eq. (10)/(11)),
///   X_a <- Retr_{X_a}(-gamma * eta),  eta = Proj_{X_a}(grad P)  or  grad,
/// with grad = Proj_{X_a}(G) the Riemannian gradient of the local cost g_a (LocalProblem),
/// G = 2 (X_a Q_aa + Xhat_s Q_sa), and P = (Q_aa + delta I)^{-1} the preconditioner applied on the
/// right, then projected onto the tangent space. Proj P Proj is symmetric positive definite on the
/// tangent space, so eta is a descent direction: <grad, eta> = tr(grad P grad^T) > 0. (Applying P
/// to the Euclidean gradient G instead is not: its normal component, which the projection removes
/// only afterwards, is scaled by P too.) The factor of Q_aa + delta I is computed once with CHOLMOD.
///
/// Safeguard (on by default, `safeguard = false` gives the paper's plain rule): the robot can
/// evaluate its own local cost g_a with its current cache, so it backtracks (halves gamma) until
/// g_a(X') <= g_a(X) - c gamma <grad, eta> (Armijo). This is purely local (no message, no
/// waiting) and keeps a constant step whenever the step is safe; it is what lets one default step
/// work across graphs, where the plain rule can diverge.
/// Preconditioned, the first trial is min(gamma, gamma*), gamma* the minimiser of the local
/// cost's exact quadratic along the straight line X - gamma eta (one more pass over Q_aa, no
/// product stored), except right after an update that took gamma at its first trial (then gamma
/// again, with no extra pass). The projection onto the tangent space spoils the preconditioner's
/// Newton scaling, so gamma itself can fail several trials in a row, each costing a retraction
/// and a sparse product, where gamma* mostly passes at once (docs/DESIGN.md "One robot's local
/// problem").
///
/// delta = precond_delta_relative * max diag(Q_aa): Q_aa is positive definite whenever the robot has
/// a shared edge (the neighbours' poses anchor it). A robot without neighbours (a team of one)
/// has the whole problem, whose cost is invariant under a global rotation and translation: Q_aa
/// is singular along the translation and nearly so along the rotation gauge, and the
/// preconditioned direction is dominated by those directions, so the safeguard shrinks the step
/// until the iterate stalls. Such a robot, preconditioned, keeps its first pose fixed: that
/// pose's gradient columns are dropped and its rows and columns of Q_aa + delta I keep only their
/// diagonal. The anchored problem has the same critical points up
/// to the gauge: its gradient with respect to the fixed pose vanishes wherever the others'
/// does (the cost's invariance under the gauge), so the reported gradnorm is the full one.
///
/// Momentum (optional): the slow modes of a team are collective (a corridor bending as a whole),
/// so each robot's successive changes keep a direction that plain steps follow slowly. With
/// momentum, Step extrapolates Y = Retr_{X_a}(beta_k Proj_{X_a}(X_a - X_prev)) and takes the
/// safeguarded step from Y; when the local cost at the result (with the same separators) is above
/// g_a(X_a), it restarts: beta back to 0 and a plain step from X_a (adaptive restart, as for
/// Nesterov's method). No message and no waiting: it is local like the rest.
///
/// After Initialize, Step performs no heap allocation (buffers are kept between calls).
#ifndef ASAPP_SOLVER_LOCAL_GRADIENT_STEP_H_
#define ASAPP_SOLVER_LOCAL_GRADIENT_STEP_H_

#include <ostream>
#include <string>

#include "asapp/common/types.h"
#include "asapp/problem/local_problem.h"
#include "asapp/solver/sparse_cholesky.h"

namespace asapp {

/// Options of the local gradient step.
struct LocalStepOptions {
  double step = 0.1;                       ///< gamma, the constant step size (> 0).
  bool precondition = true;                ///< Use P = (Q_aa + delta I)^{-1} (eq. (11)); else eq. (10).
  double precond_delta_relative = 1e-6;    ///< delta as a fraction of max diag(Q_aa).
  bool safeguard = true;                   ///< Backtrack when the local cost would rise (see above).
  double armijo = 1e-4;                    ///< Sufficient-decrease constant of the safeguard.
  int max_backtracks = 10;                 ///< Halvings before an update is skipped.
  /// Momentum on the robot's own block (see "Momentum" above; needs the safeguard): each update
  /// starts from X_a moved along its last change, by beta_k = k / (k + 3), and restarts (k = 0,
  /// a plain step from X_a) when the local cost at the result is above the cost at X_a.
  bool momentum = false;

  /// False with a reason when a field is out of range.
  bool IsValid(std::string* error) const;
};
std::ostream& operator<<(std::ostream& os, const LocalStepOptions& o);

/// What one step saw and did.
struct LocalStepResult {
  double gradnorm = 0.0;        ///< ||grad g_a(X_a)|| at the input X_a (unpreconditioned).
  double direction_norm = 0.0;  ///< ||eta|| of the direction taken.
  double step = 0.0;            ///< Step actually taken (0: update skipped by the safeguard).
  int backtracks = 0;           ///< Halvings the safeguard needed.
};

/// The per-robot update rule (see file comment). Not thread-safe: one per robot.
class LocalGradientStepper {
 public:
  /// Prepares buffers and (if preconditioning) factors Q_aa + delta I. False with a message when
  /// the factorization fails.
  bool Initialize(const LocalProblem& problem, const LocalStepOptions& options, std::string* message);

  /// One update of X_a in place with the separators Xhat_s.
  LocalStepResult Step(const Matrix& Xhat_s, Matrix* X_a);

  /// Local Riemannian gradient norm only (no update).
  double GradientNorm(const Matrix& X_a, const Matrix& Xhat_s);

  /// With the safeguard, Step keeps X_a Q_aa of the iterate it returned and reuses it when the
  /// next Step starts from that iterate (one sparse product per update instead of two). Call
  /// this whenever X_a is changed by anything but Step (checked in debug builds); it also
  /// forgets the momentum.
  void InvalidateCache();

  const LocalStepOptions& options() const { return options_; }
  /// Non-zeros of the Cholesky factor (0 without preconditioning).
  std::size_t FactorNonZeros() const { return factor_.FactorNonZeros(); }

 private:
  /// G = 2 (X_a Q_aa + Xhat_s Q_sa) into rgrad_ (keeping both products; projected later).
  void EuclideanGradient(const Matrix& X_a, const Matrix& Xhat_s);
  /// grad = Proj(G) into rgrad_ and its norm (uses the cached X_a Q_aa when valid).
  double ProjectedGradientNorm(const Matrix& X_a, const Matrix& Xhat_s);
  /// g_a(X_new) - g_a(X) from X Q_aa, X_new Q_aa and Xhat Q_sa (BX_), computed from the
  /// difference X_new - X so that tiny decreases are not lost to rounding.
  double LocalCostChange(const Matrix& X, const Matrix& X_Q, const Matrix& X_new, const Matrix& X_new_Q) const;
  /// The safeguarded (or plain) step from X_a, without momentum.
  LocalStepResult StepFrom(const Matrix& Xhat_s, Matrix* X_a);
  /// Step with momentum (see file comment).
  LocalStepResult MomentumStep(const Matrix& Xhat_s, Matrix* X_a);

  const LocalProblem* problem_ = nullptr;
  LocalStepOptions options_;
  SparseCholesky factor_;
  SparseMatrix Q_sa_;
  Matrix AX_, BX_, rgrad_, direction_, trial_, trial_Q_;
  bool product_valid_ = false;  // AX_ == X_a Q_aa for the X_a that the last Step returned
  bool full_step_held_ = false;  // the last Step was accepted at the full step, first trial
  Index anchor_columns_ = 0;     // d + 1 when the first pose is held fixed (no neighbours), else 0
  Matrix start_, start_Q_, velocity_;  // momentum: the update's X_a, its X_a Q_aa, X_a - X_prev
  bool have_previous_ = false;
  int momentum_k_ = 0;
};

}  // namespace asapp

#endif  // ASAPP_SOLVER_LOCAL_GRADIENT_STEP_H_
