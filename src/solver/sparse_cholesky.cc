#include "asapp/solver/sparse_cholesky.h"

#include <cholmod.h>

#include "asapp/common/check.h"

namespace asapp {

struct SparseCholesky::Impl {
  cholmod_common common;
  cholmod_factor* factor = nullptr;
  Index n = 0;
  // Reusable CHOLMOD buffers of cholmod_solve2 (allocated on first use, resized by CHOLMOD).
  cholmod_dense* x = nullptr;
  cholmod_dense* y = nullptr;
  cholmod_dense* e = nullptr;
  Matrix transposed;  // G^T for SolveRight
  Matrix solved;      // A^{-1} G^T for SolveRight

  Impl() {
    cholmod_start(&common);
    common.print = 0;
    common.error_handler = nullptr;
    common.final_ll = 1;  // LL^T: fails on a non-positive pivot instead of an indefinite LDL^T
    // Simplicial: with the reference BLAS of Debian it factors and solves 2-3x faster than the
    // supernodal method on pose graphs (measured for the certifying solver on the benchmarks).
    common.supernodal = CHOLMOD_SIMPLICIAL;
  }
  ~Impl() {
    FreeFactor();
    cholmod_free_dense(&x, &common);
    cholmod_free_dense(&y, &common);
    cholmod_free_dense(&e, &common);
    cholmod_finish(&common);
  }
  void FreeFactor() {
    if (factor != nullptr) cholmod_free_factor(&factor, &common);
    factor = nullptr;
    n = 0;
  }
  // Solves A X = B with B given as a column-major n x k buffer, result copied into out.
  void SolveInto(const double* b, Index k, Matrix* out) {
    cholmod_dense B;
    B.nrow = static_cast<std::size_t>(n);
    B.ncol = static_cast<std::size_t>(k);
    B.nzmax = B.nrow * B.ncol;
    B.d = B.nrow;
    B.x = const_cast<double*>(b);
    B.z = nullptr;
    B.xtype = CHOLMOD_REAL;
    B.dtype = CHOLMOD_DOUBLE;
    const int ok = cholmod_solve2(CHOLMOD_A, factor, &B, nullptr, &x, nullptr, &y, &e, &common);
    ASAPP_CHECK(ok && x != nullptr) << "cholmod_solve2 failed, status " << common.status;
    if (out->rows() != n || out->cols() != k) out->resize(n, k);
    const double* src = static_cast<const double*>(x->x);
    for (Index j = 0; j < k; ++j)
      for (Index i = 0; i < n; ++i) (*out)(i, j) = src[static_cast<std::size_t>(j) * x->d + static_cast<std::size_t>(i)];
  }
};

SparseCholesky::SparseCholesky() : impl_(std::make_unique<Impl>()) {}
SparseCholesky::~SparseCholesky() = default;
SparseCholesky::SparseCholesky(SparseCholesky&&) noexcept = default;
SparseCholesky& SparseCholesky::operator=(SparseCholesky&&) noexcept = default;

bool SparseCholesky::Factorize(const SparseMatrix& A_in, std::string* message) {
  ASAPP_CHECK(A_in.rows() == A_in.cols()) << "Factorize needs a square matrix";
  impl_->FreeFactor();
  SparseMatrix A = A_in;
  A.makeCompressed();
  cholmod_sparse view;
  view.nrow = static_cast<std::size_t>(A.rows());
  view.ncol = static_cast<std::size_t>(A.cols());
  view.nzmax = static_cast<std::size_t>(A.nonZeros());
  view.p = A.outerIndexPtr();
  view.i = A.innerIndexPtr();
  view.nz = nullptr;
  view.x = A.valuePtr();
  view.z = nullptr;
  view.stype = 1;  // symmetric, upper triangle used
  view.itype = CHOLMOD_INT;
  view.xtype = CHOLMOD_REAL;
  view.dtype = CHOLMOD_DOUBLE;
  view.sorted = 1;
  view.packed = 1;
  cholmod_common& c = impl_->common;
  cholmod_factor* L = cholmod_analyze(&view, &c);
  if (L == nullptr) {
    if (message) *message = "CHOLMOD analysis failed (status " + std::to_string(c.status) + ")";
    return false;
  }
  cholmod_factorize(&view, L, &c);
  if (c.status != CHOLMOD_OK || L->minor < L->n) {
    if (message) {
      *message = c.status == CHOLMOD_NOT_POSDEF || L->minor < L->n
                     ? "matrix is not positive definite (failed at column " + std::to_string(L->minor) + ")"
                     : "CHOLMOD factorization failed (status " + std::to_string(c.status) + ")";
    }
    cholmod_free_factor(&L, &c);
    return false;
  }
  impl_->factor = L;
  impl_->n = A.rows();
  return true;
}

bool SparseCholesky::is_factorized() const { return impl_->factor != nullptr; }

Index SparseCholesky::rows() const { return impl_->n; }

std::size_t SparseCholesky::FactorNonZeros() const {
  const cholmod_factor* L = impl_->factor;
  if (L == nullptr) return 0;
  if (L->is_super) {
    // Supernodal: count the entries of each supernode's lower-trapezoidal block.
    const auto* super = static_cast<const int*>(L->super);
    const auto* pi = static_cast<const int*>(L->pi);
    std::size_t nnz = 0;
    for (std::size_t s = 0; s < L->nsuper; ++s) {
      const std::size_t cols = static_cast<std::size_t>(super[s + 1] - super[s]);
      const std::size_t rows = static_cast<std::size_t>(pi[s + 1] - pi[s]);
      nnz += cols * rows - cols * (cols - 1) / 2;
    }
    return nnz;
  }
  const auto* colcount = static_cast<const int*>(L->nz);
  std::size_t nnz = 0;
  for (std::size_t j = 0; j < L->n; ++j) nnz += static_cast<std::size_t>(colcount[j]);
  return nnz;
}

void SparseCholesky::Solve(const Matrix& B, Matrix* X) const {
  ASAPP_CHECK(is_factorized()) << "Solve before Factorize";
  ASAPP_CHECK(B.rows() == impl_->n) << "right-hand side has " << B.rows() << " rows, factor is " << impl_->n;
  impl_->SolveInto(B.data(), B.cols(), X);
}

void SparseCholesky::SolveRight(const Matrix& G, Matrix* Y) const {
  ASAPP_CHECK(is_factorized()) << "SolveRight before Factorize";
  ASAPP_CHECK(G.cols() == impl_->n) << "G has " << G.cols() << " columns, factor is " << impl_->n;
  Matrix& Gt = impl_->transposed;
  if (Gt.rows() != G.cols() || Gt.cols() != G.rows()) Gt.resize(G.cols(), G.rows());
  Gt.noalias() = G.transpose();
  impl_->SolveInto(Gt.data(), Gt.cols(), &impl_->solved);
  if (Y->rows() != G.rows() || Y->cols() != G.cols()) Y->resize(G.rows(), G.cols());
  Y->noalias() = impl_->solved.transpose();
}

}  // namespace asapp
