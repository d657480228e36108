/// \file
/// LocalObjective and LocalRtrStepper: one robot's local problem (LocalProblem, separators held
/// fixed) solved by the Riemannian trust-region method, the baseline of the paper's Fig. 2, where
/// every robot runs a few RTR iterations on its own block per tick instead of one gradient step.
///
/// LocalObjective is robot a's cost as a RiemannianObjective on M_a = (St(d, r) x R^r)^{n_a}:
///   g_a(X_a) = tr(X_a Q_aa X_a^T) + 2 tr(X_a Q_as Xhat_s^T) + tr(Xhat_s Q_ss Xhat_s^T),
/// with the separators Xhat_s read from a matrix the caller owns (SetSeparators). At the current
/// point X (after Linearize), with M = X Q_aa + Xhat_s Q_sa (half the Euclidean gradient):
/// - grad g_a(X) = 2 (M - X Lambda), Lambda block-diagonal with d x d blocks
///   Lambda_k = sym(Y_k^T M_{Y_k}) and zero on the translations; this equals Proj_X(2 M).
/// - Hess g_a(X)[V] = Proj_X(2 (V Q_aa - V Lambda)): the Euclidean Hessian 2 V Q_aa plus the
///   Weingarten term of the Stiefel factors, the same form as LiftedObjective with Q_aa for Q and
///   the local M for X Q (and the same as LocalProblem::HessianVectorProduct).
/// - Preconditioner P[V] = Proj_X(1/2 V (Q_aa + delta I)^{-1}), one CHOLMOD factor applied on
///   the right and projected; the 1/2 matches the 2 of the Hessian, so P ~ Hess^{-1} and RTR's
///   decrement <g, P g>/2 estimates the remaining decrease. delta = precond_delta_relative *
///   max diag(Q_aa): Q_aa is definite when the robot has a shared edge and singular along the
///   global translation for a single robot, where delta only guards the factorization.
/// - Retraction: polar on each Y block, p + v on the translations.
///
/// LocalRtrStepper::Step runs MinimizeTrustRegion for `iterations` outer iterations from X_a with
/// the given separators; it has the interface of LocalGradientStepper (LocalStepResult with the
/// gradient norm at the input X_a), so the agent can use either.
#ifndef ASAPP_SOLVER_LOCAL_OBJECTIVE_H_
#define ASAPP_SOLVER_LOCAL_OBJECTIVE_H_

#include <memory>
#include <ostream>
#include <string>

#include "asapp/common/types.h"
#include "asapp/problem/local_problem.h"
#include "asapp/solver/local_gradient_step.h"
#include "asapp/solver/riemannian_trust_region.h"
#include "asapp/solver/sparse_cholesky.h"

namespace asapp {

/// Options of LocalObjective.
struct LocalObjectiveOptions {
  bool precondition = true;              ///< Use P = Proj (1/2 (Q_aa + delta I)^{-1}) Proj; else the identity.
  double precond_delta_relative = 1e-6;  ///< delta as a fraction of max diag(Q_aa) (> 0).

  /// False with a reason when a field is out of range.
  bool IsValid(std::string* error) const;
};

/// Robot a's local cost g_a as a RiemannianObjective (see file comment). Not thread-safe.
class LocalObjective : public RiemannianObjective {
 public:
  /// `problem` and `Xhat_s` (r x (d+1)m) are referenced, not copied: both must outlive the object,
  /// and a change of Xhat_s takes effect at the next Cost / Linearize.
  LocalObjective(const LocalProblem& problem, const Matrix& Xhat_s);

  /// Factorizes Q_aa + delta I (when preconditioning). False with a message when CHOLMOD fails;
  /// the objective then preconditions with the identity.
  bool Setup(const LocalObjectiveOptions& options, std::string* message = nullptr);

  /// Reads the separators from `Xhat_s` from now on (referenced, as in the constructor).
  void SetSeparators(const Matrix& Xhat_s) { Xhat_s_ = &Xhat_s; }

  /// delta of Q_aa + delta I (0 without the factor).
  double preconditioner_delta() const { return delta_; }

  /// g_a(X) with the current separators.
  double Cost(const Matrix& X) override;
  double Linearize(const Matrix& X, Matrix* gradient) override;
  void HessianVectorProduct(const Matrix& V, Matrix* HV) override;
  void Precondition(const Matrix& V, Matrix* PV) override;
  void Retract(const Matrix& V, Matrix* X_new) override;

 private:
  const LocalProblem* problem_;
  const Matrix* Xhat_s_;
  SparseMatrix Q_sa_;
  SparseCholesky factor_;
  bool have_factor_ = false;
  double delta_ = 0.0;
  Matrix X_, M_, lambda_;
};

/// Options of the local RTR update.
struct LocalRtrOptions {
  int iterations = 10;                   ///< RTR outer iterations per Step (>= 1).
  int max_inner_iterations = 200;        ///< tCG iterations per outer iteration at most (>= 1).
  LocalObjectiveOptions objective;       ///< Preconditioner of the local objective.

  /// False with a reason when a field is out of range.
  bool IsValid(std::string* error) const;
};
std::ostream& operator<<(std::ostream& os, const LocalRtrOptions& o);

/// The per-robot RTR update rule (see file comment). Not thread-safe: one per robot.
class LocalRtrStepper {
 public:
  /// Remembers `problem` (must outlive the stepper) and factorizes the preconditioner. False with
  /// a message when the options are invalid or the factorization fails.
  bool Initialize(const LocalProblem& problem, const LocalRtrOptions& options, std::string* message);

  /// Runs RTR on g_a(., Xhat_s) from X_a for options().iterations outer iterations, in place.
  /// gradnorm: ||grad g_a|| at the input X_a; direction_norm: ||X_a_new - X_a||_F; step: 1 when
  /// RTR accepted a step, else 0; backtracks: rejected trial steps.
  LocalStepResult Step(const Matrix& Xhat_s, Matrix* X_a);

  const LocalRtrOptions& options() const { return options_; }
  /// Summary of the last Step's RTR run.
  const RtrSummary& last_summary() const { return summary_; }

 private:
  const LocalProblem* problem_ = nullptr;
  LocalRtrOptions options_;
  RtrOptions rtr_;
  Matrix no_separators_;  // what the objective references between Steps (Step rebinds it)
  std::unique_ptr<LocalObjective> objective_;
  RtrSummary summary_;
  Matrix start_;
};

}  // namespace asapp

#endif  // ASAPP_SOLVER_LOCAL_OBJECTIVE_H_
