#include "asapp/problem/sparse_product.h"

#include <type_traits>

#include "asapp/common/check.h"

namespace asapp {
namespace {

using Eigen::Dynamic;

// Column j of out = sum over the stored entries (i, j) of Q of Q_ij V_i, with the row count R
// known at compile time (R > 0) or not (R == Dynamic).
template <int R>
void MultiplyRightImpl(const Matrix& V, const SparseMatrix& Q, Matrix* out) {
  const Index r = V.rows();
  const int* outer = Q.outerIndexPtr();
  const int* inner = Q.innerIndexPtr();
  const double* value = Q.valuePtr();
  const double* v = V.data();
  double* o = out->data();
  for (Index j = 0; j < Q.outerSize(); ++j) {
    Eigen::Matrix<double, R, 1> acc = Eigen::Matrix<double, R, 1>::Zero(r);
    for (int p = outer[j]; p < outer[j + 1]; ++p) {
      acc.noalias() += value[p] * Eigen::Map<const Eigen::Matrix<double, R, 1>>(v + static_cast<Index>(inner[p]) * r, r);
    }
    Eigen::Map<Eigen::Matrix<double, R, 1>>(o + j * r, r) = acc;
  }
}

// sum over columns j of <V_j, sum_i Q_ij V_i>, R as in MultiplyRightImpl.
template <int R>
double QuadraticFormImpl(const Matrix& V, const SparseMatrix& Q) {
  const Index r = V.rows();
  const int* outer = Q.outerIndexPtr();
  const int* inner = Q.innerIndexPtr();
  const double* value = Q.valuePtr();
  const double* v = V.data();
  double total = 0.0;
  for (Index j = 0; j < Q.outerSize(); ++j) {
    Eigen::Matrix<double, R, 1> acc = Eigen::Matrix<double, R, 1>::Zero(r);
    for (int p = outer[j]; p < outer[j + 1]; ++p) {
      acc.noalias() += value[p] * Eigen::Map<const Eigen::Matrix<double, R, 1>>(v + static_cast<Index>(inner[p]) * r, r);
    }
    total += acc.dot(Eigen::Map<const Eigen::Matrix<double, R, 1>>(v + j * r, r));
  }
  return total;
}

// kernel(std::integral_constant<int, R>{}) with R = r for the lifted ranks 2..6, else Dynamic.
template <typename Kernel>
decltype(auto) WithRowCount(Index r, Kernel&& kernel) {
  switch (r) {
    case 2: return kernel(std::integral_constant<int, 2>{});
    case 3: return kernel(std::integral_constant<int, 3>{});
    case 4: return kernel(std::integral_constant<int, 4>{});
    case 5: return kernel(std::integral_constant<int, 5>{});
    case 6: return kernel(std::integral_constant<int, 6>{});
    default: return kernel(std::integral_constant<int, Dynamic>{});
  }
}

}  // namespace

double QuadraticForm(const Matrix& V, const SparseMatrix& Q) {
  ASAPP_CHECK(V.cols() == Q.rows() && Q.rows() == Q.cols())
      << "tr(V Q V^T): V has " << V.cols() << " columns, Q is " << Q.rows() << "x" << Q.cols();
  ASAPP_CHECK(Q.isCompressed()) << "Q must be compressed";
  return WithRowCount(V.rows(), [&](auto rows) { return QuadraticFormImpl<decltype(rows)::value>(V, Q); });
}

void MultiplyRight(const Matrix& V, const SparseMatrix& Q, Matrix* out) {
  ASAPP_CHECK(V.cols() == Q.rows()) << "V Q: V has " << V.cols() << " columns, Q is " << Q.rows() << "x" << Q.cols();
  ASAPP_CHECK(Q.isCompressed()) << "Q must be compressed";
  if (out->rows() != V.rows() || out->cols() != Q.cols()) out->resize(V.rows(), Q.cols());
  WithRowCount(V.rows(), [&](auto rows) { MultiplyRightImpl<decltype(rows)::value>(V, Q, out); });
}

}  // namespace asapp
