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

/// Pose k's D rotation columns of an R x (D+1)n lifted matrix (R = Eigen::Dynamic: any rank).
template <int D, int R>
using RotationBlock = Eigen::Map<Eigen::Matrix<double, R, D>>;
template <int D, int R>
using ConstRotationBlock = Eigen::Map<const Eigen::Matrix<double, R, D>>;
/// A temporary of a block's shape; on the stack for ranks up to kMaxStackRank.
template <int D, int R>
using BlockTemp = Eigen::Matrix<double, R, D, 0, R == Eigen::Dynamic ? kMaxStackRank : R, D>;

template <int D, int R>
void ProjectInPlaceFixed(const Matrix& X, Matrix* V) {
  using Small = Eigen::Matrix<double, D, D>;
  const Index rows = X.rows();
  const Index n = X.cols() / (D + 1);
  for (Index k = 0; k < n; ++k) {
    const Index offset = k * (D + 1) * rows;
    const ConstRotationBlock<D, R> Y(X.data() + offset, rows, D);
    RotationBlock<D, R> W(V->data() + offset, rows, D);
    const Small S = Y.transpose().lazyProduct(W);
    const Small sym = 0.5 * (S + S.transpose());
    W.noalias() -= Y.lazyProduct(sym);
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
template <int D, int R, typename Block>
bool NewtonSchulzPolar(Block* M, const Eigen::Matrix<double, D, D>& S0) {
  using Small = Eigen::Matrix<double, D, D>;
  const Small I = Small::Identity();
  double err = (S0 - I).cwiseAbs().maxCoeff();
  if (!(err < 0.1)) return false;
  BlockTemp<D, R> Y = *M;
  Small S = S0;
  for (int k = 0; k < 6 && err > 1e-15; ++k) {
    const Small P = 0.5 * (3.0 * I - S);
    BlockTemp<D, R> next = Y.lazyProduct(P);
    Y = next;
    if (0.75 * err * err < 1e-16) break;  // the step's error 3/4 err^2 is below rounding: done
    S = Y.transpose().lazyProduct(Y);
    err = (S - I).cwiseAbs().maxCoeff();
  }
  *M = Y;
  return true;
}

template <int D, int R>
void RetractInPlaceFixed(Matrix* X, const Matrix& V, double scale) {
  using Small = Eigen::Matrix<double, D, D>;
  const Index rows = X->rows();
  const bool on_stack = R != Eigen::Dynamic || rows <= kMaxStackRank;
  const Index n = X->cols() / (D + 1);
  for (Index k = 0; k < n; ++k) {
    const Index offset = k * (D + 1) * rows;
    RotationBlock<D, R> M(X->data() + offset, rows, D);
    Eigen::Map<Eigen::Matrix<double, R, 1>> t(X->data() + offset + D * rows, rows);
    M += scale * ConstRotationBlock<D, R>(V.data() + offset, rows, D);
    t += scale * Eigen::Map<const Eigen::Matrix<double, R, 1>>(V.data() + offset + D * rows, rows);
    const Small S = M.transpose().lazyProduct(M);
    if constexpr (D == 3) {
      if (on_stack && NewtonSchulzPolar<D, R>(&M, S)) continue;
    }
    const Small inv_sqrt = InverseSqrt(S);
    if (on_stack) {
      BlockTemp<D, R> tmp = M.lazyProduct(inv_sqrt);
      M = tmp;
    } else {
      for (Index i = 0; i < rows; ++i) {
        const Eigen::Matrix<double, 1, D> row = M.row(i);
        M.row(i) = row * inv_sqrt;
      }
    }
  }
}

template <int D, int R>
struct Project {
  static void Run(const Matrix& X, Matrix* V) { ProjectInPlaceFixed<D, R>(X, V); }
};
template <int D, int R>
struct Retract {
  static void Run(Matrix* X, const Matrix& V, double scale) { RetractInPlaceFixed<D, R>(X, V, scale); }
};

/// Runs Kernel<D, R>::Run with the rank R = `rows` fixed at compile time for ranks 2..8 (whole
/// blocks in registers), Eigen::Dynamic otherwise.
template <int D, template <int, int> class Kernel, typename... Args>
void WithRank(Index rows, Args&&... args) {
  switch (rows) {
    case 2: if constexpr (D == 2) return Kernel<D, 2>::Run(args...); break;
    case 3: return Kernel<D, 3>::Run(args...);
    case 4: return Kernel<D, 4>::Run(args...);
    case 5: return Kernel<D, 5>::Run(args...);
    case 6: return Kernel<D, 6>::Run(args...);
    case 7: return Kernel<D, 7>::Run(args...);
    case 8: return Kernel<D, 8>::Run(args...);
    default: break;
  }
  Kernel<D, Eigen::Dynamic>::Run(args...);
}

}  // namespace

void LiftedTangentProjectionInPlace(const Matrix& X, Matrix* V, int d) {
  ASAPP_DCHECK(X.rows() == V->rows() && X.cols() == V->cols()) << "tangent shape mismatch";
  if (d == 2) {
    WithRank<2, Project>(X.rows(), X, V);
  } else {
    ASAPP_DCHECK(d == 3) << "dimension must be 2 or 3";
    WithRank<3, Project>(X.rows(), X, V);
  }
}

void LiftedRetractionInPlace(Matrix* X, const Matrix& V, double scale, int d) {
  ASAPP_DCHECK(X->rows() == V.rows() && X->cols() == V.cols()) << "tangent shape mismatch";
  if (d == 2) {
    WithRank<2, Retract>(X->rows(), X, V, scale);
  } else {
    ASAPP_DCHECK(d == 3) << "dimension must be 2 or 3";
    WithRank<3, Retract>(X->rows(), X, V, scale);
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
