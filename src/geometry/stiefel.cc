#include "asapp/geometry/stiefel.h"

#include <Eigen/SVD>

#include "asapp/common/check.h"

namespace asapp {

Matrix ProjectToStiefel(const Matrix& M) {
  ASAPP_CHECK(M.rows() >= M.cols()) << "St(d, r) needs r >= d, got " << M.rows() << "x" << M.cols();
  Eigen::JacobiSVD<Matrix> svd(M, Eigen::ComputeThinU | Eigen::ComputeThinV);
  return svd.matrixU() * svd.matrixV().transpose();
}

Matrix StiefelTangentProjection(const Matrix& Y, const Matrix& V) {
  ASAPP_DCHECK(Y.rows() == V.rows() && Y.cols() == V.cols()) << "tangent shape mismatch";
  const Matrix YtV = Y.transpose() * V;
  return V - Y * (0.5 * (YtV + YtV.transpose()));
}

Matrix StiefelRetraction(const Matrix& Y, const Matrix& V) { return ProjectToStiefel(Y + V); }

Matrix RandomStiefel(int r, int d, std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Matrix M(r, d);
  for (Index j = 0; j < M.cols(); ++j)
    for (Index i = 0; i < M.rows(); ++i) M(i, j) = normal(rng);
  return ProjectToStiefel(M);
}

double StiefelError(const Matrix& Y) {
  return (Y.transpose() * Y - Matrix::Identity(Y.cols(), Y.cols())).cwiseAbs().maxCoeff();
}

}  // namespace asapp
