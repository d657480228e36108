#include "asapp/problem/sparse_product.h"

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

}  // namespace

double QuadraticForm(const Matrix& V, const SparseMatrix& Q) {
  ASAPP_CHECK(V.cols() == Q.rows() && Q.rows() == Q.cols())
      << "tr(V Q V^T): V has " << V.cols() << " columns, Q is " << Q.rows() << "x" << Q.cols();
  ASAPP_CHECK(Q.isCompressed()) << "Q must be compressed";
  switch (V.rows()) {
    case 2: return QuadraticFormImpl<2>(V, Q);
    case 3: return QuadraticFormImpl<3>(V, Q);
    case 4: return QuadraticFormImpl<4>(V, Q);
    case 5: return QuadraticFormImpl<5>(V, Q);
    case 6: return QuadraticFormImpl<6>(V, Q);
    default: return QuadraticFormImpl<Dynamic>(V, Q);
  }
}

void MultiplyRight(const Matrix& V, const SparseMatrix& Q, Matrix* out) {
  ASAPP_CHECK(V.cols() == Q.rows()) << "V Q: V has " << V.cols() << " columns, Q is " << Q.rows() << "x" << Q.cols();
  ASAPP_CHECK(Q.isCompressed()) << "Q must be compressed";
  if (out->rows() != V.rows() || out->cols() != Q.cols()) out->resize(V.rows(), Q.cols());
  switch (V.rows()) {
    case 2: return MultiplyRightImpl<2>(V, Q, out);
    case 3: return MultiplyRightImpl<3>(V, Q, out);
    case 4: return MultiplyRightImpl<4>(V, Q, out);
    case 5: return MultiplyRightImpl<5>(V, Q, out);
    case 6: return MultiplyRightImpl<6>(V, Q, out);
    default: return MultiplyRightImpl<Dynamic>(V, Q, out);
  }
}

}  // namespace asapp
