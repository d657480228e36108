// SparseCholesky is the public face of the one CHOLMOD wrapper, internal::CholmodFactor
// (src/solver/cholmod_factor.h): analysis and numeric factorization in one call.
#include "asapp/solver/sparse_cholesky.h"

#include "asapp/common/check.h"
#include "cholmod_factor.h"

namespace asapp {

struct SparseCholesky::Impl {
  internal::CholmodFactor factor;
};

SparseCholesky::SparseCholesky() : impl_(std::make_unique<Impl>()) {}
SparseCholesky::~SparseCholesky() = default;
SparseCholesky::SparseCholesky(SparseCholesky&&) noexcept = default;
SparseCholesky& SparseCholesky::operator=(SparseCholesky&&) noexcept = default;

bool SparseCholesky::Factorize(const SparseMatrix& A, std::string* message) {
  ASAPP_CHECK(A.rows() == A.cols()) << "Factorize needs a square matrix";
  impl_ = std::make_unique<Impl>();  // a new pattern: start from a fresh analysis
  if (!A.isCompressed()) {
    SparseMatrix compressed = A;
    compressed.makeCompressed();
    return impl_->factor.Analyze(compressed, 1, message) && impl_->factor.Factorize(compressed, message);
  }
  return impl_->factor.Analyze(A, 1, message) && impl_->factor.Factorize(A, message);
}

bool SparseCholesky::is_factorized() const { return impl_->factor.is_factorized(); }

Index SparseCholesky::rows() const { return impl_->factor.is_factorized() ? impl_->factor.rows() : 0; }

std::size_t SparseCholesky::FactorNonZeros() const {
  return impl_->factor.is_factorized() ? impl_->factor.FactorNonZeros() : 0;
}

void SparseCholesky::Solve(const Matrix& B, Matrix* X) const {
  ASAPP_CHECK(is_factorized()) << "Solve before Factorize";
  impl_->factor.Solve(B, X);
}

void SparseCholesky::SolveRight(const Matrix& G, Matrix* Y) const {
  ASAPP_CHECK(is_factorized()) << "SolveRight before Factorize";
  impl_->factor.SolveRight(G, Y);
}

}  // namespace asapp
