/// \file
/// LiftedObjective: the cost f(X) = tr(X Q X^T) of the rank-r relaxation (P2) of a whole pose graph
/// as a RiemannianObjective for the trust-region solver, on M = (St(d, r) x R^r)^n.
///
/// X is r x (d+1)n (layout in common/types.h); any r >= d works with one object, so the
/// Riemannian staircase reuses it (and its preconditioner) at every rank. At the current point:
/// - Euclidean gradient 2 X Q; Riemannian gradient 2 (X Q - X Lambda), with the block-diagonal
///   Lambda(X) whose k-th d x d block is Lambda_k = sym(Y_k^T (X Q)_{Y_k}) (zero on the p
///   entries). This is the tangent projection of 2 X Q, docs/DESIGN.md.
/// - Hessian: Hess f(X)[V] = Proj_X(2 V (Q - Lambda(X))) = Proj_X(2 V S(X)), the Euclidean
///   Hessian 2 V Q plus the Weingarten correction of the Stiefel factors (Absil, Mahony, Trumpf,
///   "An extrinsic look at the Riemannian Hessian", 2013; the same form as SE-Sync, Rosen et al. IJRR 2019).
///   S(X) = Q - Lambda(X) is also the certificate matrix (certificate.h).
/// - Preconditioner (LiftedPreconditioner), an approximation P ~ Hess^{-1} on the tangent space:
///   * kDataMatrix: P[V] = Proj_X(1/2 V (Q + delta I)^{-1}), one CHOLMOD factor of Q + delta I
///     applied on the right, then projected (cheap per application, factorized once). Q is PSD and
///     singular (global translation; more for graphs without cycles), so delta > 0 makes it definite;
///     the 1/2 matches the 2 of the Hessian.
///   * kTangentHessian: the exact Hessian in tangent coordinates, H = 2 B^T (S(X) + delta I) B,
///     factorized at every new point (src/solver/tangent_hessian.h), so tCG takes Newton steps in a
///     few iterations even where the Kronecker form preconditions badly (the projection discards
///     normal components that soft modes of S couple to; docs/DESIGN.md "Numerics of the
///     certifying solver"). Where H + 2 delta_t I is not definite it retries with the
///     data-matrix delta, then falls back to kDataMatrix for that point.
///   * kAdaptive (default): kDataMatrix until one point's tCG has cost more than
///     adaptive_switch_ratio (2) tangent factorizations (costs counted in flops, so runs are deterministic), then kTangentHessian;
///     decided afresh at every rank, since the tangent factor grows with it.
///   delta = preconditioner_shift * max_i Q_ii for Q + delta I (1e-6: P stays close to the
///   pseudo-inverse on the directions that matter, the factorization stays stable), and
///   tangent_shift * max_i Q_ii for the tangent Hessian (1e-10: it must stay below the soft modes of
///   the Hessian, or Newton steps degrade to CG on them; it only has to make the gauge directions,
///   exact zeros of the Hessian, definite). With P ~ Hess^{-1},
///   <g, P g>/2 estimates the remaining decrease (RTR's stopping test).
/// - Cost and X Q are summed edge by edge from the residuals X_j - X_i T_ij: tr(X Q X^T) formed
///   from the product X Q loses ~|p|^2 max(tau) eps to cancellation, enough to stall the gradient
///   norm where the translations are large; the residual form does not.
/// - Retraction: polar on each Y block, p + v on the translations.
#ifndef ASAPP_SOLVER_LIFTED_OBJECTIVE_H_
#define ASAPP_SOLVER_LIFTED_OBJECTIVE_H_

#include <memory>
#include <string>

#include "asapp/common/types.h"
#include "asapp/graph/measurement.h"
#include "asapp/solver/riemannian_trust_region.h"

namespace asapp {

/// Which preconditioner LiftedObjective applies (see file comment).
enum class LiftedPreconditioner {
  kNone,            ///< The identity.
  kDataMatrix,      ///< Cholesky of Q + delta I applied on the right, factorized once.
  kTangentHessian,  ///< Cholesky of the tangent-coordinate Hessian at every new point.
  kAdaptive,        ///< kDataMatrix, switching to kTangentHessian when tCG gets expensive.
};

/// "none", "data-matrix", "tangent-hessian" or "adaptive".
std::string PreconditionerName(LiftedPreconditioner preconditioner);

/// Options of LiftedObjective.
struct LiftedObjectiveOptions {
  LiftedPreconditioner preconditioner = LiftedPreconditioner::kAdaptive;  ///< Which preconditioner.
  double preconditioner_shift = 1e-6;  ///< delta / max_i Q_ii of the data-matrix factor Q + delta I.
  double tangent_shift = 1e-10;        ///< delta / max_i Q_ii of the tangent Hessian H + 2 delta I.
  double adaptive_switch_ratio = 2.0;  ///< kAdaptive switches when one point's tCG cost this many tangent factorizations.

  /// True when the fields are in range; otherwise false and, if `error` is set, the reason.
  bool IsValid(std::string* error) const;
};

/// f(X) = tr(X Q X^T) on (St(d, r) x R^r)^n with the Cholesky preconditioner (see file comment).
class LiftedObjective : public RiemannianObjective {
 public:
  /// The problem of the measurements `ms` over n poses in dimension d (builds Q).
  LiftedObjective(int d, std::size_t n, const Measurements& ms, const LiftedObjectiveOptions& options = {});
  ~LiftedObjective() override;
  LiftedObjective(const LiftedObjective&) = delete;
  LiftedObjective& operator=(const LiftedObjective&) = delete;

  /// Analyzes and factorizes the preconditioner (a no-op for kNone). Returns false with the reason
  /// when CHOLMOD fails; the objective then falls back to the identity preconditioner.
  bool Setup(std::string* message = nullptr);

  int dim() const { return d_; }
  /// The connection Laplacian Q, (d+1)n square.
  const SparseMatrix& Q() const { return Q_; }
  /// delta of the preconditioner (0 before Setup or without it).
  double preconditioner_delta() const { return delta_; }
  /// Non-zeros of the Cholesky factor (0 without it).
  std::size_t FactorNonZeros() const;
  /// Numeric factorizations done so far (1 for kDataMatrix after Setup).
  int factorizations() const { return factorizations_; }
  /// Whether the tangent-coordinate Hessian preconditions the current point.
  bool using_tangent_hessian() const { return use_tangent_now_; }

  /// f(X), summed edge by edge (accurate for large coordinates, see lifted_kernels).
  double Cost(const Matrix& X) override;
  double Linearize(const Matrix& X, Matrix* gradient) override;
  void HessianVectorProduct(const Matrix& V, Matrix* HV) override;
  void Precondition(const Matrix& V, Matrix* PV) override;
  void Retract(const Matrix& V, Matrix* X_new) override;

  /// The current point (after Linearize).
  const Matrix& point() const { return X_; }
  /// Lambda(X) at the current point: d x dn, block k = sym(Y_k^T (X Q)_{Y_k}).
  const Matrix& lambda_blocks() const { return lambda_; }

 private:
  struct Impl;
  void RefreshPreconditioner();
  int d_ = 0;
  SparseMatrix Q_;
  LiftedObjectiveOptions options_;
  double delta_ = 0.0;
  double tangent_delta_ = 0.0;
  int factorizations_ = 0;
  bool tangent_mode_ = false;     // kAdaptive has switched (or kTangentHessian)
  bool use_tangent_now_ = false;  // the tangent factor holds the current point
  long precondition_calls_ = 0;   // since the last Linearize
  Index adaptive_rank_ = -1;      // rows of the iterate kAdaptive last decided for
  std::unique_ptr<Impl> impl_;
  Matrix X_, XQ_, lambda_;
};

}  // namespace asapp

#endif  // ASAPP_SOLVER_LIFTED_OBJECTIVE_H_
