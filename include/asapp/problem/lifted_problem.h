/// \file
/// LiftedProblem: the rank-r relaxation (P2) of a whole pose graph, f(X) = tr(X Q X^T).
///
/// X is r x (d+1)n (layout in common/types.h), on (St(d, r) x R^r)^n. Formulas (docs/DESIGN.md):
/// - Euclidean gradient: 2 X Q.
/// - Riemannian gradient: per Y block G_Y - Y sym(Y^T G_Y); p columns unchanged.
/// - Riemannian Hessian-vector product at X along the tangent V:
///     Hess f(X)[V] = Proj_X(2 V Q - V Lambda(X)),
///   where Lambda(X) is block diagonal with d x d blocks sym(Y_k^T G_Yk) (and 0 for the p
///   entries), the Weingarten correction of the Stiefel factors (cf. SE-Sync's SESyncProblem).
/// With r = d and SE(d) poses this is the MLE (P1) cost in asapp's scaling (no 1/2).
#ifndef ASAPP_PROBLEM_LIFTED_PROBLEM_H_
#define ASAPP_PROBLEM_LIFTED_PROBLEM_H_

#include "asapp/common/types.h"
#include "asapp/graph/pose_graph.h"

namespace asapp {

/// Cost, gradients and Hessian of (P2) for one pose graph.
class LiftedProblem {
 public:
  /// The problem of all measurements of `graph`.
  explicit LiftedProblem(const PoseGraph& graph);
  /// The problem of `ms` over n poses in dimension d (indices of `ms` in [0, n)).
  LiftedProblem(int d, std::size_t n, const Measurements& ms);

  int dim() const { return d_; }
  Index num_poses() const { return n_; }
  /// The connection Laplacian, (d+1)n square.
  const SparseMatrix& Q() const { return Q_; }

  /// tr(X Q X^T).
  double Cost(const Matrix& X) const;
  /// 2 X Q.
  Matrix EuclideanGradient(const Matrix& X) const;
  /// Riemannian gradient at X.
  Matrix RiemannianGradient(const Matrix& X) const;
  /// Riemannian gradient from a precomputed Euclidean gradient G = 2 X Q.
  Matrix RiemannianGradient(const Matrix& X, const Matrix& G) const;
  /// Riemannian Hessian at X applied to the tangent vector V.
  Matrix HessianVectorProduct(const Matrix& X, const Matrix& V) const;
  /// Tangent projection at X.
  Matrix ProjectTangent(const Matrix& X, const Matrix& V) const;
  /// Retraction at X.
  Matrix Retract(const Matrix& X, const Matrix& V) const;

 private:
  int d_ = 0;
  Index n_ = 0;
  SparseMatrix Q_;
};

/// V Lambda(X) with Lambda from the Euclidean gradient G (see file comment): each Y block of V is
/// multiplied by sym(Y_k^T G_Yk), p columns become 0. Shared with the per-robot problem.
Matrix ApplyStiefelCurvature(const Matrix& X, const Matrix& G, const Matrix& V, int d);

}  // namespace asapp

#endif  // ASAPP_PROBLEM_LIFTED_PROBLEM_H_
