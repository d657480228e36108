#include "asapp/problem/lifted_problem.h"

#include "asapp/common/check.h"
#include "asapp/geometry/lifted.h"
#include "asapp/problem/connection_laplacian.h"
#include "asapp/problem/sparse_product.h"

namespace asapp {

LiftedProblem::LiftedProblem(const PoseGraph& graph)
    : LiftedProblem(graph.dim(), graph.num_poses(), graph.measurements()) {}

LiftedProblem::LiftedProblem(int d, std::size_t n, const Measurements& ms)
    : d_(d), n_(static_cast<Index>(n)), Q_(BuildConnectionLaplacian(d, n, ms)) {}

double LiftedProblem::Cost(const Matrix& X) const {
  ASAPP_CHECK(X.cols() == Q_.rows()) << "X has " << X.cols() << " columns, Q is " << Q_.rows();
  Matrix XQ;
  MultiplyRight(X, Q_, &XQ);
  return XQ.cwiseProduct(X).sum();
}

Matrix LiftedProblem::EuclideanGradient(const Matrix& X) const {
  ASAPP_CHECK(X.cols() == Q_.rows()) << "X has " << X.cols() << " columns, Q is " << Q_.rows();
  Matrix G;
  MultiplyRight(X, Q_, &G);
  G *= 2.0;
  return G;
}

Matrix LiftedProblem::RiemannianGradient(const Matrix& X) const {
  return RiemannianGradient(X, EuclideanGradient(X));
}

Matrix LiftedProblem::RiemannianGradient(const Matrix& X, const Matrix& G) const {
  ASAPP_CHECK(X.rows() == G.rows() && X.cols() == G.cols()) << "gradient shape mismatch";
  Matrix P = G;
  LiftedTangentProjectionInPlace(X, &P, d_);
  return P;
}

Matrix LiftedProblem::HessianVectorProduct(const Matrix& X, const Matrix& V) const {
  const Matrix G = EuclideanGradient(X);
  return LiftedTangentProjection(X, 2.0 * (V * Q_) - ApplyStiefelCurvature(X, G, V, d_), d_);
}

Matrix LiftedProblem::ProjectTangent(const Matrix& X, const Matrix& V) const {
  return LiftedTangentProjection(X, V, d_);
}

Matrix LiftedProblem::Retract(const Matrix& X, const Matrix& V) const { return LiftedRetraction(X, V, d_); }

Matrix ApplyStiefelCurvature(const Matrix& X, const Matrix& G, const Matrix& V, int d) {
  ASAPP_CHECK(X.rows() == G.rows() && X.cols() == G.cols() && X.rows() == V.rows() && X.cols() == V.cols())
      << "shape mismatch";
  Matrix out = Matrix::Zero(V.rows(), V.cols());
  for (Index k = 0; k < NumLiftedPoses(X, d); ++k) {
    const Index c = k * (d + 1);
    const Matrix S = X.middleCols(c, d).transpose() * G.middleCols(c, d);
    out.middleCols(c, d) = V.middleCols(c, d) * (0.5 * (S + S.transpose()));
  }
  return out;
}

}  // namespace asapp
