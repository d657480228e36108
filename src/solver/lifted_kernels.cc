#include "lifted_kernels.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>

#include "asapp/common/check.h"

namespace asapp {
namespace internal {
namespace {

using Eigen::Dynamic;

template <int D>
using Small = Eigen::Matrix<double, D, D>;

template <int D>
double EdgeCostImpl(const Matrix& X, const std::vector<EdgeTerm>& edges, Matrix* XQ) {
  const Index r = X.rows();
  Eigen::Matrix<double, Dynamic, D> EY(r, D);
  Vector Ep(r);
  double f = 0.0;
  if (XQ != nullptr) XQ->setZero(r, X.cols());
  for (const EdgeTerm& e : edges) {
    const Eigen::Map<const Small<D>> R(e.R);
    const Eigen::Map<const Eigen::Matrix<double, D, 1>> t(e.t);
    const Index ci = e.i * (D + 1), cj = e.j * (D + 1);
    EY = X.middleCols<D>(cj);
    EY.noalias() -= X.middleCols<D>(ci) * R;
    Ep = X.col(cj + D) - X.col(ci + D);
    Ep.noalias() -= X.middleCols<D>(ci) * t;
    f += e.kappa * EY.squaredNorm() + e.tau * Ep.squaredNorm();
    if (XQ != nullptr) {
      XQ->middleCols<D>(cj) += e.kappa * EY;
      XQ->col(cj + D) += e.tau * Ep;
      XQ->middleCols<D>(ci).noalias() -= (e.kappa * EY) * R.transpose();
      XQ->middleCols<D>(ci).noalias() -= (e.tau * Ep) * t.transpose();
      XQ->col(ci + D) -= e.tau * Ep;
    }
  }
  return f;
}

template <int D>
void LambdaImpl(const Matrix& X, const Matrix& XQ, Matrix* lambda) {
  const Index n = X.cols() / (D + 1);
  for (Index k = 0; k < n; ++k) {
    const Index c = k * (D + 1);
    const Small<D> S = X.middleCols<D>(c).transpose() * XQ.middleCols<D>(c);
    lambda->middleCols<D>(k * D) = 0.5 * (S + S.transpose());
  }
}

template <int D>
void SubtractLambdaImpl(const Matrix& V, const Matrix& lambda, Matrix* W) {
  const Index n = V.cols() / (D + 1);
  for (Index k = 0; k < n; ++k) {
    const Index c = k * (D + 1);
    const Small<D> L = lambda.middleCols<D>(k * D);
    W->middleCols<D>(c).noalias() -= V.middleCols<D>(c) * L;
  }
}

template <int D>
void ProjectImpl(const Matrix& X, Matrix* V) {
  const Index n = X.cols() / (D + 1);
  for (Index k = 0; k < n; ++k) {
    const Index c = k * (D + 1);
    const Small<D> S = X.middleCols<D>(c).transpose() * V->middleCols<D>(c);
    const Small<D> sym = 0.5 * (S + S.transpose());
    V->middleCols<D>(c).noalias() -= X.middleCols<D>(c) * sym;
  }
}

template <int D>
void RetractImpl(const Matrix& X, const Matrix& V, Matrix* out) {
  const Index n = X.cols() / (D + 1);
  const Index r = X.rows();
  Eigen::Matrix<double, Dynamic, D> M(r, D);  // allocated once, reused for every block
  Eigen::SelfAdjointEigenSolver<Small<D>> eig;
  for (Index k = 0; k < n; ++k) {
    const Index c = k * (D + 1);
    M = X.middleCols<D>(c) + V.middleCols<D>(c);
    const Small<D> gram = M.transpose() * M;
    eig.compute(gram);
    const Eigen::Matrix<double, D, 1> inv_sqrt = eig.eigenvalues().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
    const Small<D> W = eig.eigenvectors() * inv_sqrt.asDiagonal() * eig.eigenvectors().transpose();
    out->middleCols<D>(c).noalias() = M * W;
    out->col(c + D) = X.col(c + D) + V.col(c + D);
  }
}

void CheckShape(const Matrix& A, const Matrix& B, int d) {
  ASAPP_CHECK(d == 2 || d == 3) << "dimension must be 2 or 3, got " << d;
  ASAPP_CHECK(A.rows() == B.rows() && A.cols() == B.cols()) << "shape mismatch: " << A.rows() << "x" << A.cols()
                                                            << " vs " << B.rows() << "x" << B.cols();
  ASAPP_CHECK(A.cols() % (d + 1) == 0) << "column count " << A.cols() << " is not a multiple of " << d + 1;
}

}  // namespace

std::vector<EdgeTerm> MakeEdgeTerms(const Measurements& ms) {
  std::vector<EdgeTerm> edges(ms.size());
  for (std::size_t k = 0; k < ms.size(); ++k) {
    const RelativeMeasurement& m = ms[k];
    const int d = m.dim();
    ASAPP_CHECK(d == 2 || d == 3) << "measurement dimension must be 2 or 3";
    EdgeTerm& e = edges[k];
    e.i = static_cast<Index>(m.i);
    e.j = static_cast<Index>(m.j);
    for (int c = 0; c < d; ++c) {
      e.t[c] = m.t(c);
      for (int a = 0; a < d; ++a) e.R[c * d + a] = m.R(a, c);
    }
    e.kappa = m.kappa;
    e.tau = m.tau;
  }
  return edges;
}

double EdgeCost(const Matrix& X, const std::vector<EdgeTerm>& edges, int d, Matrix* XQ) {
  ASAPP_CHECK(d == 2 || d == 3) << "dimension must be 2 or 3, got " << d;
  ASAPP_CHECK(X.cols() % (d + 1) == 0) << "column count " << X.cols() << " is not a multiple of " << d + 1;
  return d == 2 ? EdgeCostImpl<2>(X, edges, XQ) : EdgeCostImpl<3>(X, edges, XQ);
}

double Inner(const Matrix& A, const Matrix& B) {
  ASAPP_DCHECK(A.rows() == B.rows() && A.cols() == B.cols()) << "inner product of different shapes";
  return Eigen::Map<const Vector>(A.data(), A.size()).dot(Eigen::Map<const Vector>(B.data(), B.size()));
}

void ComputeLambdaBlocks(const Matrix& X, const Matrix& XQ, int d, Matrix* lambda) {
  CheckShape(X, XQ, d);
  const Index n = X.cols() / (d + 1);
  if (lambda->rows() != d || lambda->cols() != d * n) lambda->resize(d, d * n);
  if (d == 2) LambdaImpl<2>(X, XQ, lambda);
  else LambdaImpl<3>(X, XQ, lambda);
}

void SubtractLambda(const Matrix& V, const Matrix& lambda, int d, Matrix* W) {
  CheckShape(V, *W, d);
  ASAPP_CHECK(lambda.rows() == d && lambda.cols() == d * (V.cols() / (d + 1))) << "lambda has the wrong shape";
  if (d == 2) SubtractLambdaImpl<2>(V, lambda, W);
  else SubtractLambdaImpl<3>(V, lambda, W);
}

void ProjectTangentInPlace(const Matrix& X, int d, Matrix* V) {
  CheckShape(X, *V, d);
  if (d == 2) ProjectImpl<2>(X, V);
  else ProjectImpl<3>(X, V);
}

void RetractPolar(const Matrix& X, const Matrix& V, int d, Matrix* out) {
  CheckShape(X, V, d);
  ASAPP_CHECK(out != &X && out != &V) << "RetractPolar output aliases an input";
  if (out->rows() != X.rows() || out->cols() != X.cols()) out->resize(X.rows(), X.cols());
  if (d == 2) RetractImpl<2>(X, V, out);
  else RetractImpl<3>(X, V, out);
}

Matrix NearestRotation(const Matrix& M) {
  ASAPP_CHECK(M.rows() == M.cols() && (M.rows() == 2 || M.rows() == 3)) << "NearestRotation needs 2x2 or 3x3";
  if (M.rows() == 2) {
    const double theta = std::atan2(M(1, 0) - M(0, 1), M(0, 0) + M(1, 1));
    Matrix R(2, 2);
    R << std::cos(theta), -std::sin(theta), std::sin(theta), std::cos(theta);
    return R;
  }
  const Eigen::Matrix3d A = M;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU();
  if ((U * svd.matrixV().transpose()).determinant() < 0.0) U.col(2) *= -1.0;
  return U * svd.matrixV().transpose();
}

}  // namespace internal
}  // namespace asapp
