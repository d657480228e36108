// One robot's coarse vectors (see coarse_space.h).
#include "coarse_space.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <utility>

#include "asapp/common/check.h"

namespace asapp {
namespace internal {

namespace {

// Orthonormal rows spanning M's (from the eigenvectors of the small Gram matrix M M^T), rows
// below 1e-6 of the largest singular value dropped (dependent up to the eigensolver's rounding).
Matrix OrthonormalRows(const Matrix& M) {
  Eigen::SelfAdjointEigenSolver<Matrix> eig(M * M.transpose());
  const Vector& lambda = eig.eigenvalues();  // ascending
  const double top = lambda.size() > 0 ? lambda(lambda.size() - 1) : 0.0;
  Index first = 0;
  while (first < lambda.size() && !(lambda(first) > 1e-12 * top)) ++first;
  const Index kept = lambda.size() - first;
  return lambda.tail(kept).cwiseSqrt().cwiseInverse().asDiagonal() * eig.eigenvectors().rightCols(kept).transpose();
}

}  // namespace

void CoarseSpace::Build(const Matrix& X_a, int d, int levels) {
  d_ = d;
  const Index b = d + 1;
  ASAPP_CHECK(X_a.cols() % b == 0) << "X_a has " << X_a.cols() << " columns, not a multiple of " << b;
  const Index r = X_a.rows(), w = r + 1;
  n_ = X_a.cols() / b;
  levels = std::max(1, levels);
  const double half_width = levels > 1 ? 2.0 / (levels - 1) : 0.0;
  auto weight = [&](Index k, int l) {
    if (levels == 1) return 1.0;
    const double s = n_ > 1 ? 2.0 * static_cast<double>(k) / static_cast<double>(n_ - 1) - 1.0 : 0.0;
    return std::max(0.0, 1.0 - std::abs(s - (-1.0 + l * half_width)) / half_width);
  };
  support_.assign(static_cast<std::size_t>(levels), Matrix());
  first_.assign(static_cast<std::size_t>(levels), 0);
  offset_.assign(static_cast<std::size_t>(levels) + 1, 0);
  for (int l = 0; l < levels; ++l) {
    const auto i = static_cast<std::size_t>(l);
    Index lo = n_, hi = -1;
    for (Index k = 0; k < n_; ++k)
      if (weight(k, l) > 0.0) lo = std::min(lo, k), hi = k;
    offset_[i + 1] = offset_[i];
    if (hi < lo) continue;  // a hat between two poses: no support
    // Level l's raw vectors on its support: w_l(k) times X_a's rows and the translation
    // indicator, orthonormalized within the level (the rows of a straight trajectory are nearly
    // dependent), so that the levels together are as well conditioned as the hats.
    Matrix S = Matrix::Zero(w, (hi - lo + 1) * b);
    for (Index k = lo; k <= hi; ++k) {
      const double wk = weight(k, l);
      S.block(0, (k - lo) * b, r, b) = wk * X_a.middleCols(k * b, b);
      S(r, (k - lo) * b + d) = wk;
    }
    support_[i] = OrthonormalRows(S) * S;
    first_[i] = lo * b;
    offset_[i + 1] = offset_[i] + support_[i].rows();
  }
  B_ = Matrix::Zero(offset_.back(), X_a.cols());
  for (std::size_t i = 0; i < support_.size(); ++i) {
    if (support_[i].size() > 0) B_.block(offset_[i], first_[i], support_[i].rows(), support_[i].cols()) = support_[i];
  }
  R_ = OrthonormalRows(B_);
}

void CoarseSpace::Coefficients(const Eigen::Ref<const Matrix>& V, Matrix* C) const {
  ASAPP_CHECK(V.cols() == n_ * (d_ + 1)) << "V has " << V.cols() << " columns, the coarse space " << n_ * (d_ + 1);
  Matrix VB = Matrix::Zero(V.rows(), B_.rows());
  for (std::size_t l = 0; l < support_.size(); ++l) {
    const Matrix& S = support_[l];
    if (S.size() > 0) VB.middleCols(offset_[l], S.rows()).noalias() = V.middleCols(first_[l], S.cols()) * S.transpose();
  }
  C->noalias() = VB * R_.transpose();
}

void CoarseSpace::AddCorrection(const Eigen::Ref<const Matrix>& E, Eigen::Ref<Matrix> out) const {
  ASAPP_CHECK(E.cols() == size() && out.rows() == E.rows() && out.cols() == n_ * (d_ + 1))
      << "coarse correction of the wrong shape";
  const Matrix F = E * R_;
  for (std::size_t l = 0; l < support_.size(); ++l) {
    const Matrix& S = support_[l];
    if (S.size() > 0) out.middleCols(first_[l], S.cols()).noalias() += F.middleCols(offset_[l], S.rows()) * S;
  }
}

}  // namespace internal
}  // namespace asapp
