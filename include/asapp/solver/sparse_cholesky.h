/// \file
/// SparseCholesky: a sparse Cholesky factorization A = L L^T (SuiteSparse CHOLMOD behind a pimpl,
/// so no CHOLMOD header leaks into asapp's public API).
///
/// Used by the preconditioners: factor once, then solve many times. Solve and SolveRight reuse
/// CHOLMOD's workspace and the output matrices, so after the first call with a given shape they
/// do not allocate (the agent's hot loop relies on this). One object must not be used by two
/// threads at once; give each robot its own.
#ifndef ASAPP_SOLVER_SPARSE_CHOLESKY_H_
#define ASAPP_SOLVER_SPARSE_CHOLESKY_H_

#include <cstddef>
#include <memory>
#include <string>

#include "asapp/common/types.h"

namespace asapp {

/// Sparse Cholesky factor of a symmetric positive definite matrix (see file comment).
class SparseCholesky {
 public:
  SparseCholesky();
  ~SparseCholesky();
  SparseCholesky(SparseCholesky&&) noexcept;
  SparseCholesky& operator=(SparseCholesky&&) noexcept;
  SparseCholesky(const SparseCholesky&) = delete;
  SparseCholesky& operator=(const SparseCholesky&) = delete;

  /// Factorizes the square matrix A (symmetric positive definite; only its upper triangle is
  /// read). On failure (e.g. A not positive definite) returns false and, if `message` is not
  /// null, says why; the object is then not factorized.
  bool Factorize(const SparseMatrix& A, std::string* message = nullptr);

  bool is_factorized() const;
  /// Size n of the factorized matrix.
  Index rows() const;
  /// Number of non-zeros of the factor L.
  std::size_t FactorNonZeros() const;

  /// X = A^{-1} B for B of size n x k. X is resized when its shape differs.
  void Solve(const Matrix& B, Matrix* X) const;
  /// Y = G A^{-1} for G of size k x n (the right-preconditioner of row-major gradients).
  void SolveRight(const Matrix& G, Matrix* Y) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace asapp

#endif  // ASAPP_SOLVER_SPARSE_CHOLESKY_H_
