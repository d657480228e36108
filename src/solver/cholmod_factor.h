// Private to src/solver: a CHOLMOD simplicial LL^T factor with a reusable symbolic analysis.
//
// Why not SparseCholesky (include/asapp/solver/sparse_cholesky.h)? The certifying solver factors
// several matrices with one sparsity pattern (the preconditioner Q + delta I, then S + sigma I for
// each certificate check) and wants the analysis once; and on pose-graph matrices with a
// reference BLAS the simplicial factorization is faster than CHOLMOD's default supernodal one
// (docs/DESIGN.md "Numerics of the certifying solver").
//
// The fill-reducing ordering is AMD on the block graph (one node per pose, blocks of size b),
// expanded to the b scalars of each block: the same quality as AMD on the scalar pattern at a
// fraction of the analysis time.
#ifndef ASAPP_SRC_SOLVER_CHOLMOD_FACTOR_H_
#define ASAPP_SRC_SOLVER_CHOLMOD_FACTOR_H_

#include <cstddef>
#include <memory>
#include <string>

#include "asapp/common/types.h"

namespace asapp {
namespace internal {

/// LL^T factor of a sparse symmetric positive definite matrix (see file comment). Not thread-safe.
class CholmodFactor {
 public:
  CholmodFactor();
  ~CholmodFactor();
  CholmodFactor(const CholmodFactor&) = delete;
  CholmodFactor& operator=(const CholmodFactor&) = delete;

  /// Symbolic analysis of the pattern of the square matrix A (full symmetric storage; the upper
  /// triangle is what CHOLMOD reads), ordered by AMD on its block graph with blocks of
  /// `block_size` scalars (A.rows() must be a multiple). Returns false with a message on failure.
  bool Analyze(const SparseMatrix& A, int block_size, std::string* message = nullptr);

  /// Takes over the symbolic analysis of `other` (which must be analyzed), so that both can hold
  /// numeric factors of matrices with the same pattern at once.
  void CopySymbolic(const CholmodFactor& other);

  /// Numeric factorization of A, whose pattern must be the analyzed one (same nonzero count).
  /// Returns false when A is not positive definite (numerically), with the failing column in
  /// the message; the factor is then unusable until the next successful Factorize.
  bool Factorize(const SparseMatrix& A, std::string* message = nullptr);

  bool is_analyzed() const;
  bool is_factorized() const;
  Index rows() const;
  /// Non-zeros of the factor L (after Analyze).
  std::size_t FactorNonZeros() const;
  /// Floating-point operations of one numeric factorization, as CHOLMOD's analysis counted them.
  double FactorFlops() const;

  /// X = A^{-1} B, B and X column-major n x k (X resized if needed).
  void Solve(const Matrix& B, Matrix* X) const;
  /// Y = G A^{-1} for G of size k x n (row-major use: each row of G is a right-hand side).
  void SolveRight(const Matrix& G, Matrix* Y) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace internal
}  // namespace asapp

#endif  // ASAPP_SRC_SOLVER_CHOLMOD_FACTOR_H_
