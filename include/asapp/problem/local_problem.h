/// \file
/// LocalProblem: robot a's block of (P2) with its neighbours' separators held fixed.
///
/// Local ordering: robot a's n_a poses first (its X_a, r x (d+1)n_a), then the m neighbour poses it
/// shares edges with (Xhat_s, r x (d+1)m, the cached separators, possibly stale). From the private
/// and shared edges of RobotView we build the local Laplacian [[Q_aa, Q_as], [Q_sa, Q_ss]], so
///   g_a(X_a) = tr(X_a Q_aa X_a^T) + 2 tr(X_a Q_as Xhat_s^T) + tr(Xhat_s Q_ss Xhat_s^T)
/// equals h_a(X_a) + sum_b f_ab(X_a, Xhat_b) exactly (paper eq. (8)). Q_aa holds the private edges
/// and the own-endpoint blocks of the shared edges. Euclidean gradient: 2 (X_a Q_aa + Xhat_s Q_sa).
/// Hessian as in LiftedProblem, with Q_aa and the local gradient. With fresh separators the local
/// gradient equals robot a's block of the global gradient.
#ifndef ASAPP_PROBLEM_LOCAL_PROBLEM_H_
#define ASAPP_PROBLEM_LOCAL_PROBLEM_H_

#include "asapp/common/types.h"
#include "asapp/graph/partition.h"

namespace asapp {

/// Cost and derivatives of one robot's local problem (see file comment).
class LocalProblem {
 public:
  /// Builds the local Laplacian of `view` (only what the robot knows).
  explicit LocalProblem(const RobotView& view);

  int dim() const { return d_; }
  Index num_own_poses() const { return n_own_; }
  Index num_neighbour_poses() const { return n_nbr_; }
  /// Global indices of own poses (columns of X_a in blocks of d+1).
  const std::vector<std::size_t>& own_poses() const { return own_poses_; }
  /// Global indices of neighbour separator poses (columns of Xhat_s in blocks of d+1).
  const std::vector<std::size_t>& neighbour_poses() const { return neighbour_poses_; }

  const SparseMatrix& Q_aa() const { return Q_aa_; }  ///< (d+1)n_a square.
  const SparseMatrix& Q_as() const { return Q_as_; }  ///< (d+1)n_a x (d+1)m.
  const SparseMatrix& Q_ss() const { return Q_ss_; }  ///< (d+1)m square.

  /// g_a(X_a) with the separators Xhat_s (r x (d+1)m; may have zero columns when m = 0).
  double Cost(const Matrix& X_a, const Matrix& Xhat_s) const;
  /// 2 (X_a Q_aa + Xhat_s Q_sa).
  Matrix EuclideanGradient(const Matrix& X_a, const Matrix& Xhat_s) const;
  /// Riemannian gradient at X_a.
  Matrix RiemannianGradient(const Matrix& X_a, const Matrix& Xhat_s) const;
  /// Riemannian Hessian of g_a at X_a applied to the tangent vector V.
  Matrix HessianVectorProduct(const Matrix& X_a, const Matrix& Xhat_s, const Matrix& V) const;

  /// Columns of the global X that form X_a (copied out).
  Matrix ExtractOwn(const Matrix& X_global) const;
  /// Columns of the global X that form Xhat_s (copied out).
  Matrix ExtractNeighbours(const Matrix& X_global) const;

 private:
  int d_ = 0;
  Index n_own_ = 0, n_nbr_ = 0;
  std::vector<std::size_t> own_poses_, neighbour_poses_;
  SparseMatrix Q_aa_, Q_as_, Q_sa_, Q_ss_;
};

}  // namespace asapp

#endif  // ASAPP_PROBLEM_LOCAL_PROBLEM_H_
