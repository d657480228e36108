#include "asapp/geometry/lifted.h"

#include <Eigen/Eigenvalues>
#include <algorithm>

#include "asapp/common/check.h"
#include "asapp/geometry/stiefel.h"

namespace asapp {
namespace {

void CheckLiftedShape(const Matrix& X, int d) {
  ASAPP_CHECK(d == 2 || d == 3) << "dimension must be 2 or 3, got " << d;
  ASAPP_CHECK(X.cols() % (d + 1) == 0) << "lifted matrix has " << X.cols()
                                       << " columns, not a multiple of d+1 = " << d + 1;
  ASAPP_CHECK(X.rows() >= d) << "relaxation rank " << X.rows() << " below d = " << d;
}

}  // namespace

Matrix LiftedTangentProjection(const Matrix& X, const Matrix& V, int d) {
  CheckLiftedShape(X, d);
  ASAPP_CHECK(X.rows() == V.rows() && X.cols() == V.cols()) << "tangent shape mismatch";
  Matrix P = V;
  const Index n = NumLiftedPoses(X, d);
  for (Index k = 0; k < n; ++k) {
    const Index c = k * (d + 1);
    P.middleCols(c, d) = StiefelTangentProjection(X.middleCols(c, d), V.middleCols(c, d));
  }
  return P;
}

Matrix LiftedRetraction(const Matrix& X, const Matrix& V, int d) {
  CheckLiftedShape(X, d);
  ASAPP_CHECK(X.rows() == V.rows() && X.cols() == V.cols()) << "tangent shape mismatch";
  Matrix Z = X + V;
  const Index n = NumLiftedPoses(X, d);
  for (Index k = 0; k < n; ++k) {
    const Index c = k * (d + 1);
    Z.middleCols(c, d) = ProjectToStiefel(Z.middleCols(c, d));
  }
  return Z;
}

namespace {

constexpr int kMaxStackRank = 16;  // ranks up to this use a stack buffer in the retraction

template <int D>
void ProjectInPlaceFixed(const Matrix& X, Matrix* V) {
  using Small = Eigen::Matrix<double, D, D>;
  const Index n = X.cols() / (D + 1);
  for (Index k = 0; k < n; ++k) {
    const Index c = k * (D + 1);
    auto Y = X.middleCols<D>(c);
    auto W = V->middleCols<D>(c);
    const Small S = Y.transpose().lazyProduct(W);
    const Small sym = 0.5 * (S + S.transpose());
    W -= Y.lazyProduct(sym);
  }
}

/// S^{-1/2} of a symmetric positive definite D x D matrix (the polar factor's right side).
template <int D>
Eigen::Matrix<double, D, D> InverseSqrt(const Eigen::Matrix<double, D, D>& S) {
  if constexpr (D == 2) {
    // Closed form: sqrt(S) = (S + s I) / t with s = sqrt(det S), t = sqrt(tr S + 2 s), so
    // S^{-1/2} = t (S + s I)^{-1} = adj(S + s I) / (s t). Exact to rounding for the near-identity
    // S of a retraction (s ~ 1, t ~ 2); about 4x cheaper than the eigensolver.
    const double a = S(0, 0), b = S(0, 1), c = S(1, 1);
    const double s = std::sqrt(std::max(a * c - b * b, 1e-300));
    const double t = std::sqrt(a + c + 2.0 * s);
    Eigen::Matrix2d inv;
    inv << c + s, -b, -b, a + s;
    return inv / (s * t);
  } else {
    // Iterative (QL) eigensolver: computeDirect's closed form leaves Y^T Y - I at ~1e-9.
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, D, D>> eig(S);
    return eig.eigenvectors() * eig.eigenvalues().cwiseMax(1e-300).cwiseSqrt().cwiseInverse().asDiagonal() *
           eig.eigenvectors().transpose();
  }
}

/// Near the Stiefel manifold (max |M^T M - I| < 0.1, the usual size of a gradient step) the polar
/// factor by Newton-Schulz steps M <- M (3 I - M^T M) / 2: each maps the error E of M^T M = I + E
/// to about 3/4 E^2, so at most four steps reach rounding, several times cheaper than a 3 x 3
/// eigensolver. False (M untouched) when M is too far for it.
template <int D, typename Block>
bool NewtonSchulzPolar(Block* M, const Eigen::Matrix<double, D, D>& S0) {
  using Small = Eigen::Matrix<double, D, D>;
  const Small I = Small::Identity();
  double err = (S0 - I).cwiseAbs().maxCoeff();
  if (!(err < 0.1)) return false;
  Eigen::Matrix<double, Eigen::Dynamic, D, 0, kMaxStackRank, D> Y = *M;
  Small S = S0;
  for (int k = 0; k < 6 && err > 1e-15; ++k) {
    const Small P = 0.5 * (3.0 * I - S);
    Eigen::Matrix<double, Eigen::Dynamic, D, 0, kMaxStackRank, D> next = Y.lazyProduct(P);
    Y = next;
    S = Y.transpose().lazyProduct(Y);
    err = (S - I).cwiseAbs().maxCoeff();
  }
  *M = Y;
  return true;
}

template <int D>
void RetractInPlaceFixed(Matrix* X, const Matrix& V, double scale) {
  using Small = Eigen::Matrix<double, D, D>;
  const Index n = X->cols() / (D + 1);
  for (Index k = 0; k < n; ++k) {
    const Index c = k * (D + 1);
    auto M = X->middleCols<D>(c);
    M += scale * V.middleCols<D>(c);
    X->col(c + D) += scale * V.col(c + D);
    const Small S = M.transpose().lazyProduct(M);
    if constexpr (D == 3) {
      if (M.rows() <= kMaxStackRank && NewtonSchulzPolar<D>(&M, S)) continue;
    }
    const Small inv_sqrt = InverseSqrt(S);
    if (M.rows() <= kMaxStackRank) {
      Eigen::Matrix<double, Eigen::Dynamic, D, 0, kMaxStackRank, D> tmp = M.lazyProduct(inv_sqrt);
      M = tmp;
    } else {
      for (Index i = 0; i < M.rows(); ++i) {
        const Eigen::Matrix<double, 1, D> row = M.row(i);
        M.row(i) = row * inv_sqrt;
      }
    }
  }
}

}  // namespace

void LiftedTangentProjectionInPlace(const Matrix& X, Matrix* V, int d) {
  ASAPP_DCHECK(X.rows() == V->rows() && X.cols() == V->cols()) << "tangent shape mismatch";
  if (d == 2) {
    ProjectInPlaceFixed<2>(X, V);
  } else {
    ASAPP_DCHECK(d == 3) << "dimension must be 2 or 3";
    ProjectInPlaceFixed<3>(X, V);
  }
}

void LiftedRetractionInPlace(Matrix* X, const Matrix& V, double scale, int d) {
  ASAPP_DCHECK(X->rows() == V.rows() && X->cols() == V.cols()) << "tangent shape mismatch";
  if (d == 2) {
    RetractInPlaceFixed<2>(X, V, scale);
  } else {
    ASAPP_DCHECK(d == 3) << "dimension must be 2 or 3";
    RetractInPlaceFixed<3>(X, V, scale);
  }
}

Matrix ProjectToLifted(const Matrix& M, int d) {
  CheckLiftedShape(M, d);
  Matrix Z = M;
  for (Index k = 0; k < NumLiftedPoses(M, d); ++k) {
    const Index c = k * (d + 1);
    Z.middleCols(c, d) = ProjectToStiefel(M.middleCols(c, d));
  }
  return Z;
}

double LiftedStiefelError(const Matrix& X, int d) {
  CheckLiftedShape(X, d);
  double err = 0.0;
  for (Index k = 0; k < NumLiftedPoses(X, d); ++k)
    err = std::max(err, StiefelError(X.middleCols(k * (d + 1), d)));
  return err;
}

Matrix RandomLiftedPoint(int r, int d, Index n, std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Matrix X(r, (d + 1) * n);
  for (Index k = 0; k < n; ++k) {
    const Index c = k * (d + 1);
    X.middleCols(c, d) = RandomStiefel(r, d, rng);
    for (int i = 0; i < r; ++i) X(i, c + d) = normal(rng);
  }
  return X;
}

Matrix RandomLiftedTangent(const Matrix& X, int d, std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Matrix V(X.rows(), X.cols());
  for (Index j = 0; j < V.cols(); ++j)
    for (Index i = 0; i < V.rows(); ++i) V(i, j) = normal(rng);
  return LiftedTangentProjection(X, V, d);
}

Matrix LiftPoses(const Poses& poses, const Matrix& lift) {
  ASAPP_CHECK(!poses.empty()) << "no poses to lift";
  const int d = poses.front().dim();
  ASAPP_CHECK(lift.cols() == d) << "lift has " << lift.cols() << " columns, poses are " << d << "D";
  Matrix X(lift.rows(), (d + 1) * static_cast<Index>(poses.size()));
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const Index c = static_cast<Index>(k) * (d + 1);
    X.middleCols(c, d) = lift * poses[k].R;
    X.col(c + d) = lift * poses[k].t;
  }
  return X;
}

Matrix PosesToMatrix(const Poses& poses) {
  ASAPP_CHECK(!poses.empty()) << "no poses";
  const int d = poses.front().dim();
  return LiftPoses(poses, Matrix::Identity(d, d));
}

Poses MatrixToPoses(const Matrix& T, int d) {
  CheckLiftedShape(T, d);
  ASAPP_CHECK(T.rows() == d) << "expected a " << d << "-row matrix, got " << T.rows();
  Poses poses(static_cast<std::size_t>(NumLiftedPoses(T, d)));
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const Index c = static_cast<Index>(k) * (d + 1);
    poses[k].R = T.middleCols(c, d);
    poses[k].t = T.col(c + d);
  }
  return poses;
}

Matrix RandomLift(int r, int d, std::mt19937& rng) { return RandomStiefel(r, d, rng); }

}  // namespace asapp
