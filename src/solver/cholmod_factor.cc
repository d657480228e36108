#include "cholmod_factor.h"

#include <cholmod.h>

#include <algorithm>
#include <vector>

#include "asapp/common/check.h"

namespace asapp {
namespace internal {
namespace {

// A non-owning CHOLMOD view of a compressed Eigen matrix (symmetric, upper triangle read).
cholmod_sparse View(const SparseMatrix& A) {
  ASAPP_CHECK(A.isCompressed()) << "CHOLMOD view needs a compressed matrix";
  cholmod_sparse v;
  v.nrow = static_cast<std::size_t>(A.rows());
  v.ncol = static_cast<std::size_t>(A.cols());
  v.nzmax = static_cast<std::size_t>(A.nonZeros());
  v.p = const_cast<int*>(A.outerIndexPtr());
  v.i = const_cast<int*>(A.innerIndexPtr());
  v.nz = nullptr;
  v.x = const_cast<double*>(A.valuePtr());
  v.z = nullptr;
  v.stype = 1;
  v.itype = CHOLMOD_INT;
  v.xtype = CHOLMOD_REAL;
  v.dtype = CHOLMOD_DOUBLE;
  v.sorted = 1;
  v.packed = 1;
  return v;
}

// Y = G A^{-1} with A = P^T L L^T P read straight from a simplicial LL^T factor (CHOLMOD keeps the
// diagonal first in every column). Each of the n "components" is an R-vector (the k = rows of G
// right-hand sides side by side), so one pass over L per triangle serves every right-hand side;
// cholmod_solve2 walks L once per group of four. `work` holds n R-vectors.
template <int R>
void SolveRightSimplicial(const cholmod_factor& L, const Matrix& G, Matrix* Y, Matrix* work) {
  using Vec = Eigen::Matrix<double, R, 1>;
  const Index k = G.rows(), n = static_cast<Index>(L.n);
  const auto* p = static_cast<const int*>(L.p);
  const auto* nz = static_cast<const int*>(L.nz);
  const auto* row = static_cast<const int*>(L.i);
  const auto* x = static_cast<const double*>(L.x);
  const auto* perm = static_cast<const int*>(L.Perm);
  if (work->rows() != k || work->cols() != n) work->resize(k, n);
  double* w = work->data();
  auto at = [&](Index j) { return Eigen::Map<Vec>(w + j * k, k); };
  for (Index j = 0; j < n; ++j) at(j) = Eigen::Map<const Vec>(G.data() + static_cast<Index>(perm[j]) * k, k);
  for (Index j = 0; j < n; ++j) {  // L y = P b
    const int start = p[j], end = p[j] + nz[j];
    at(j) /= x[start];
    const Vec yj = at(j);
    for (int q = start + 1; q < end; ++q) at(row[q]) -= x[q] * yj;
  }
  for (Index j = n - 1; j >= 0; --j) {  // L^T z = y
    const int start = p[j], end = p[j] + nz[j];
    // Four independent partial sums: one running sum would make every nonzero wait for the
    // previous one's add (its latency, not the memory reads, bounded this pass).
    Vec acc0 = at(j), acc1 = Vec::Zero(k), acc2 = Vec::Zero(k), acc3 = Vec::Zero(k);
    int q = start + 1;
    for (; q + 3 < end; q += 4) {
      acc0 -= x[q] * at(row[q]);
      acc1 -= x[q + 1] * at(row[q + 1]);
      acc2 -= x[q + 2] * at(row[q + 2]);
      acc3 -= x[q + 3] * at(row[q + 3]);
    }
    for (; q < end; ++q) acc0 -= x[q] * at(row[q]);
    at(j) = ((acc0 + acc1) + (acc2 + acc3)) / x[start];
  }
  if (Y->rows() != k || Y->cols() != n) Y->resize(k, n);
  for (Index j = 0; j < n; ++j) Eigen::Map<Vec>(Y->data() + static_cast<Index>(perm[j]) * k, k) = at(j);
}

}  // namespace

struct CholmodFactor::Impl {
  cholmod_common common;
  cholmod_factor* factor = nullptr;
  bool numeric_ok = false;
  Index n = 0;
  Index pattern_nnz = 0;
  double flops = 0.0;
  // Reusable buffers of cholmod_solve2 and of SolveRight.
  mutable cholmod_dense* x = nullptr;
  mutable cholmod_dense* y = nullptr;
  mutable cholmod_dense* e = nullptr;
  mutable Matrix transposed;

  Impl() {
    cholmod_start(&common);
    common.print = 0;
    common.error_handler = nullptr;
    common.supernodal = CHOLMOD_SIMPLICIAL;  // faster than supernodal with a reference BLAS
    common.final_ll = 1;                     // LL^T: a non-positive pivot is reported, not absorbed
  }
  ~Impl() {
    Free();
    cholmod_free_dense(&x, &common);
    cholmod_free_dense(&y, &common);
    cholmod_free_dense(&e, &common);
    cholmod_finish(&common);
  }
  void Free() {
    if (factor != nullptr) cholmod_free_factor(&factor, &common);
    factor = nullptr;
    numeric_ok = false;
    n = 0;
    pattern_nnz = 0;
  }
  // A^{-1} B for a column-major n x k buffer; the result is left in `x`.
  void SolveBuffer(const double* b, Index k) const {
    cholmod_dense B;
    B.nrow = static_cast<std::size_t>(n);
    B.ncol = static_cast<std::size_t>(k);
    B.nzmax = B.nrow * B.ncol;
    B.d = B.nrow;
    B.x = const_cast<double*>(b);
    B.z = nullptr;
    B.xtype = CHOLMOD_REAL;
    B.dtype = CHOLMOD_DOUBLE;
    auto* self = const_cast<Impl*>(this);
    const int ok = cholmod_solve2(CHOLMOD_A, factor, &B, nullptr, &x, nullptr, &y, &e, &self->common);
    ASAPP_CHECK(ok && x != nullptr) << "cholmod_solve2 failed, status " << common.status;
  }
};

CholmodFactor::CholmodFactor() : impl_(std::make_unique<Impl>()) {}
CholmodFactor::~CholmodFactor() = default;

bool CholmodFactor::Analyze(const SparseMatrix& A, int block_size, std::string* message) {
  ASAPP_CHECK(A.rows() == A.cols()) << "Analyze needs a square matrix";
  ASAPP_CHECK(block_size >= 1 && A.rows() % block_size == 0)
      << "size " << A.rows() << " is not a multiple of the block size " << block_size;
  impl_->Free();
  const Index b = block_size, nb = A.rows() / b;
  // Upper-triangular pattern of the block graph, built column by column with a marker array.
  std::vector<int> col_ptr(static_cast<std::size_t>(nb) + 1, 0), rows;
  rows.reserve(static_cast<std::size_t>(A.nonZeros() / (b * b) + nb));
  std::vector<Index> mark(static_cast<std::size_t>(nb), -1);
  for (Index J = 0; J < nb; ++J) {
    const std::size_t start = rows.size();
    for (Index j = J * b; j < (J + 1) * b; ++j) {
      for (SparseMatrix::InnerIterator it(A, j); it; ++it) {
        const Index I = it.row() / b;
        if (I <= J && mark[static_cast<std::size_t>(I)] != J) {
          mark[static_cast<std::size_t>(I)] = J;
          rows.push_back(static_cast<int>(I));
        }
      }
    }
    std::sort(rows.begin() + static_cast<std::ptrdiff_t>(start), rows.end());
    col_ptr[static_cast<std::size_t>(J) + 1] = static_cast<int>(rows.size());
  }
  cholmod_common& c = impl_->common;
  cholmod_sparse pattern;
  pattern.nrow = pattern.ncol = static_cast<std::size_t>(nb);
  pattern.nzmax = rows.size();
  pattern.p = col_ptr.data();
  pattern.i = rows.data();
  pattern.nz = nullptr;
  pattern.x = pattern.z = nullptr;
  pattern.stype = 1;
  pattern.itype = CHOLMOD_INT;
  pattern.xtype = CHOLMOD_PATTERN;
  pattern.dtype = CHOLMOD_DOUBLE;
  pattern.sorted = 1;
  pattern.packed = 1;
  std::vector<int> block_perm(static_cast<std::size_t>(nb));
  if (!cholmod_amd(&pattern, nullptr, 0, block_perm.data(), &c)) {
    if (message) *message = "AMD ordering failed (CHOLMOD status " + std::to_string(c.status) + ")";
    return false;
  }
  std::vector<int> perm(static_cast<std::size_t>(A.rows()));
  for (Index k = 0; k < nb; ++k)
    for (Index s = 0; s < b; ++s)
      perm[static_cast<std::size_t>(k * b + s)] = static_cast<int>(block_perm[static_cast<std::size_t>(k)] * b + s);
  SparseMatrix Ac = A;
  Ac.makeCompressed();
  cholmod_sparse view = View(Ac);
  c.nmethods = 1;
  c.method[0].ordering = CHOLMOD_GIVEN;
  impl_->factor = cholmod_analyze_p(&view, perm.data(), nullptr, 0, &c);
  if (impl_->factor == nullptr) {
    if (message) *message = "CHOLMOD analysis failed (status " + std::to_string(c.status) + ")";
    return false;
  }
  impl_->n = A.rows();
  impl_->pattern_nnz = A.nonZeros();
  impl_->flops = c.fl;
  return true;
}

void CholmodFactor::CopySymbolic(const CholmodFactor& other) {
  ASAPP_CHECK(other.is_analyzed()) << "CopySymbolic from a factor that was not analyzed";
  impl_->Free();
  impl_->factor = cholmod_copy_factor(other.impl_->factor, &impl_->common);
  ASAPP_CHECK(impl_->factor != nullptr) << "cholmod_copy_factor failed";
  impl_->n = other.impl_->n;
  impl_->pattern_nnz = other.impl_->pattern_nnz;
  impl_->flops = other.impl_->flops;
}

bool CholmodFactor::Factorize(const SparseMatrix& A, std::string* message) {
  ASAPP_CHECK(is_analyzed()) << "Factorize before Analyze";
  ASAPP_CHECK(A.rows() == impl_->n && A.cols() == impl_->n) << "matrix size differs from the analyzed one";
  ASAPP_CHECK(A.nonZeros() == impl_->pattern_nnz) << "pattern differs from the analyzed one";
  ASAPP_CHECK(A.isCompressed()) << "Factorize needs a compressed matrix";
  cholmod_common& c = impl_->common;
  cholmod_sparse view = View(A);
  impl_->numeric_ok = false;
  const int ok = cholmod_factorize(&view, impl_->factor, &c);
  const cholmod_factor* L = impl_->factor;
  if (!ok || c.status != CHOLMOD_OK || L->minor < L->n) {
    if (message) {
      *message = L->minor < L->n ? "not positive definite (pivot " + std::to_string(L->minor) + " of " +
                                       std::to_string(L->n) + ")"
                                 : "CHOLMOD factorization failed (status " + std::to_string(c.status) + ")";
    }
    return false;
  }
  impl_->numeric_ok = true;
  return true;
}

bool CholmodFactor::is_analyzed() const { return impl_->factor != nullptr; }
bool CholmodFactor::is_factorized() const { return impl_->factor != nullptr && impl_->numeric_ok; }
Index CholmodFactor::rows() const { return impl_->n; }

std::size_t CholmodFactor::FactorNonZeros() const {
  if (impl_->factor == nullptr) return 0;
  const cholmod_factor* L = impl_->factor;
  const auto* count = static_cast<const int*>(L->ColCount);
  std::size_t nnz = 0;
  for (std::size_t j = 0; j < L->n; ++j) nnz += static_cast<std::size_t>(count[j]);
  return nnz;
}

double CholmodFactor::FactorFlops() const { return impl_->factor != nullptr ? impl_->flops : 0.0; }

void CholmodFactor::Solve(const Matrix& B, Matrix* X) const {
  ASAPP_CHECK(is_factorized()) << "Solve without a valid factorization";
  ASAPP_CHECK(B.rows() == impl_->n) << "right-hand side has " << B.rows() << " rows, factor is " << impl_->n;
  impl_->SolveBuffer(B.data(), B.cols());
  if (X->rows() != B.rows() || X->cols() != B.cols()) X->resize(B.rows(), B.cols());
  const auto* src = static_cast<const double*>(impl_->x->x);
  const std::size_t ld = impl_->x->d;
  for (Index j = 0; j < B.cols(); ++j)
    std::copy(src + static_cast<std::size_t>(j) * ld, src + static_cast<std::size_t>(j) * ld + static_cast<std::size_t>(B.rows()),
              X->col(j).data());
}

void CholmodFactor::SolveRight(const Matrix& G, Matrix* Y) const {
  ASAPP_CHECK(is_factorized()) << "SolveRight without a valid factorization";
  ASAPP_CHECK(G.cols() == impl_->n) << "G has " << G.cols() << " columns, factor is " << impl_->n;
  const cholmod_factor& L = *impl_->factor;
  if (!L.is_super && L.is_ll && L.xtype == CHOLMOD_REAL && L.itype == CHOLMOD_INT && Y != &G) {
    switch (G.rows()) {  // the lifted ranks: one pass over L for all right-hand sides
      case 3: return SolveRightSimplicial<3>(L, G, Y, &impl_->transposed);
      case 4: return SolveRightSimplicial<4>(L, G, Y, &impl_->transposed);
      case 5: return SolveRightSimplicial<5>(L, G, Y, &impl_->transposed);
      case 6: return SolveRightSimplicial<6>(L, G, Y, &impl_->transposed);
      case 7: return SolveRightSimplicial<7>(L, G, Y, &impl_->transposed);
      case 8: return SolveRightSimplicial<8>(L, G, Y, &impl_->transposed);
      default: break;
    }
  }
  Matrix& Gt = impl_->transposed;
  if (Gt.rows() != G.cols() || Gt.cols() != G.rows()) Gt.resize(G.cols(), G.rows());
  Gt.noalias() = G.transpose();
  impl_->SolveBuffer(Gt.data(), Gt.cols());
  if (Y->rows() != G.rows() || Y->cols() != G.cols()) Y->resize(G.rows(), G.cols());
  const auto* src = static_cast<const double*>(impl_->x->x);
  const std::size_t ld = impl_->x->d;
  for (Index i = 0; i < G.rows(); ++i) {
    const double* column = src + static_cast<std::size_t>(i) * ld;
    for (Index j = 0; j < G.cols(); ++j) (*Y)(i, j) = column[j];
  }
}

}  // namespace internal
}  // namespace asapp
