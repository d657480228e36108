// Private to src/solver: allocation-free block kernels of the lifted problem (P2) for the hot
// loops of the trust-region solver and the certificate.
//
// Same mathematics as geometry/lifted.h and problem/lifted_problem.h (X is r x (d+1)n, block k in
// columns [k(d+1), (k+1)(d+1)), Y_k the first d of them), but written for speed: fixed-size d x d
// algebra, no temporaries per block, and a sparse product V Q that walks Q's columns.
#ifndef ASAPP_SRC_SOLVER_LIFTED_KERNELS_H_
#define ASAPP_SRC_SOLVER_LIFTED_KERNELS_H_

#include <vector>

#include "asapp/common/types.h"
#include "asapp/graph/measurement.h"

namespace asapp {
namespace internal {

/// One measurement in the flat form the edge kernels read: T_ij = [[R, t], [0, 1]], W = diag(kappa I, tau).
struct EdgeTerm {
  Index i = 0, j = 0;     ///< Pose indices.
  double R[9] = {};       ///< R_ij, column-major d x d.
  double t[3] = {};       ///< t_ij.
  double kappa = 0.0;     ///< Rotation weight.
  double tau = 0.0;       ///< Translation weight.
};

/// The flat edge list of `ms`.
std::vector<EdgeTerm> MakeEdgeTerms(const Measurements& ms);

/// f(X) = sum_e tr(E_e W_e E_e^T) with the residuals E_e = X_j - X_i T_ij (r x (d+1)), summed
/// edge by edge: the same value as tr(X Q X^T) without the cancellation of large translations
/// against large weights that the product X Q suffers from. When `XQ` is not null it receives
/// X Q = sum_e (block j: E_e W_e, block i: -E_e W_e T_ij^T), likewise accurate.
double EdgeCost(const Matrix& X, const std::vector<EdgeTerm>& edges, int d, Matrix* XQ);

/// Frobenius inner product <A, B> = tr(A^T B) of two matrices of the same shape.
double Inner(const Matrix& A, const Matrix& B);

/// The multiplier blocks of the first-order condition (SE-Sync's Lambda, docs/DESIGN.md "The certifying solver"):
/// Lambda_k = sym(Y_k^T (X Q)_{Y_k}), stored side by side in the d x dn matrix `lambda`.
/// `XQ` is X Q (r x (d+1)n).
void ComputeLambdaBlocks(const Matrix& X, const Matrix& XQ, int d, Matrix* lambda);

/// W_{Y_k} -= V_{Y_k} Lambda_k for every block (the p columns of W are left as they are).
void SubtractLambda(const Matrix& V, const Matrix& lambda, int d, Matrix* W);

/// V <- Proj_X(V): V_{Y_k} - Y_k sym(Y_k^T V_{Y_k}) per block, p columns unchanged.
void ProjectTangentInPlace(const Matrix& X, int d, Matrix* V);

/// out = Retr_X(V): polar retraction of every Y block, M (M^T M)^{-1/2} with M = Y_k + V_{Y_k}
/// (computed from the symmetric eigendecomposition of the d x d Gram matrix), and p + v on the
/// translation columns. `out` may not alias X or V.
void RetractPolar(const Matrix& X, const Matrix& V, int d, Matrix* out);

/// Nearest rotation to the d x d matrix M (d = 2 or 3) in the Frobenius norm, like ProjectToSO
/// (geometry/rotation.h) but without dynamic-size SVD: for d = 2 the rotation by
/// atan2(M_10 - M_01, M_00 + M_11), for d = 3 a fixed-size SVD with the determinant fixed.
Matrix NearestRotation(const Matrix& M);

}  // namespace internal
}  // namespace asapp

#endif  // ASAPP_SRC_SOLVER_LIFTED_KERNELS_H_
