#include "certificate_assembler.h"

#include <algorithm>

#include "asapp/common/check.h"

namespace asapp {
namespace internal {
namespace {

// Position of entry (row, col) in the compressed storage of A (must exist).
Index EntryIndex(const SparseMatrix& A, Index row, Index col) {
  const int* begin = A.innerIndexPtr() + A.outerIndexPtr()[col];
  const int* end = A.innerIndexPtr() + A.outerIndexPtr()[col + 1];
  const int* it = std::lower_bound(begin, end, static_cast<int>(row));
  ASAPP_CHECK(it != end && *it == row) << "entry (" << row << ", " << col << ") not in the pattern";
  return static_cast<Index>(it - A.innerIndexPtr());
}

}  // namespace

CertificateAssembler::CertificateAssembler(int d, const SparseMatrix& Q) : d_(d) {
  ASAPP_CHECK(d == 2 || d == 3) << "dimension must be 2 or 3, got " << d;
  ASAPP_CHECK(Q.rows() == Q.cols() && Q.rows() % (d + 1) == 0) << "Q must be (d+1)n square";
  const Index b = d + 1, n = Q.rows() / b;
  std::vector<Triplet> triplets;
  triplets.reserve(static_cast<std::size_t>(Q.nonZeros() + n * b * b));
  for (Index j = 0; j < Q.outerSize(); ++j)
    for (SparseMatrix::InnerIterator it(Q, j); it; ++it) triplets.emplace_back(it.row(), it.col(), it.value());
  for (Index k = 0; k < n; ++k)
    for (Index r = 0; r < b; ++r)
      for (Index c = 0; c < b; ++c) triplets.emplace_back(k * b + r, k * b + c, 0.0);
  pattern_.resize(Q.rows(), Q.cols());
  pattern_.setFromTriplets(triplets.begin(), triplets.end());
  pattern_.makeCompressed();
  lambda_index_.resize(static_cast<std::size_t>(n * d * d));
  for (Index k = 0; k < n; ++k)
    for (int a = 0; a < d; ++a)
      for (int c = 0; c < d; ++c)
        lambda_index_[static_cast<std::size_t>((k * d + a) * d + c)] = EntryIndex(pattern_, k * b + a, k * b + c);
  diagonal_index_.resize(static_cast<std::size_t>(pattern_.rows()));
  for (Index i = 0; i < pattern_.rows(); ++i) diagonal_index_[static_cast<std::size_t>(i)] = EntryIndex(pattern_, i, i);
}

void CertificateAssembler::Assemble(const Matrix* lambda, double shift, double relative_shift, SparseMatrix* A) const {
  const Index n = pattern_.rows() / (d_ + 1);
  if (A->nonZeros() != pattern_.nonZeros() || A->rows() != pattern_.rows() || !A->isCompressed()) {
    *A = pattern_;
  } else {
    std::copy(pattern_.valuePtr(), pattern_.valuePtr() + pattern_.nonZeros(), A->valuePtr());
  }
  double* value = A->valuePtr();
  for (const Index i : diagonal_index_) value[i] += shift + relative_shift * value[i];
  if (lambda != nullptr) {
    ASAPP_CHECK(lambda->rows() == d_ && lambda->cols() == d_ * n) << "lambda must be d x dn";
    for (Index k = 0; k < n; ++k)
      for (int a = 0; a < d_; ++a)
        for (int c = 0; c < d_; ++c)
          value[lambda_index_[static_cast<std::size_t>((k * d_ + a) * d_ + c)]] -= (*lambda)(a, k * d_ + c);
  }
}

}  // namespace internal
}  // namespace asapp
