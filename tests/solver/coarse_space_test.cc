// One robot's coarse vectors (src/solver/coarse_space.h): orthonormal, the structured products
// equal the dense ones, and the hats span what they should (rigid motions, piecewise-linear
// bends with kinks only at their nodes).
#include <gtest/gtest.h>

#include <Eigen/QR>

#include <cmath>
#include <random>

#include "asapp/geometry/lifted.h"
#include "solver/coarse_space.h"

namespace asapp {
namespace {

using internal::CoarseSpace;

constexpr int kD = 3;
constexpr Index kRank = 5;

// n random lifted poses: Stiefel blocks and translations of size ~10.
Matrix RandomPoses(Index n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Matrix X(kRank, n * (kD + 1));
  for (Index k = 0; k < n; ++k) {
    Matrix A(kRank, kD);
    for (Index i = 0; i < A.size(); ++i) A.data()[i] = g(rng);
    Eigen::HouseholderQR<Matrix> qr(A);
    X.middleCols(k * (kD + 1), kD) = qr.householderQ() * Matrix::Identity(kRank, kD);
    for (Index i = 0; i < kRank; ++i) X(i, k * (kD + 1) + kD) = 10.0 * g(rng);
  }
  return X;
}

Matrix Random(Index rows, Index cols, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Matrix M(rows, cols);
  for (Index i = 0; i < M.size(); ++i) M.data()[i] = g(rng);
  return M;
}

// Distance of each row of W from U's row span (U orthonormal rows).
double OutOfSpan(const Matrix& W, const Matrix& U) { return (W - (W * U.transpose()) * U).norm() / W.norm(); }

TEST(CoarseSpaceTest, OrthonormalAndTheStructuredProductsMatchTheDenseOnes) {
  const Index n = 40;
  const Matrix X = RandomPoses(n, 1);
  for (int levels : {1, 2, 4, 9}) {
    CoarseSpace space;
    space.Build(X, kD, levels);
    const Matrix& U = space.dense();
    ASSERT_EQ(U.rows(), space.size());
    EXPECT_EQ(space.size(), levels * (kRank + 1)) << "levels " << levels;
    EXPECT_LT((U * U.transpose() - Matrix::Identity(U.rows(), U.rows())).norm(), 1e-9) << "levels " << levels;
    for (Index p : {Index{1}, kRank, Index{7}}) {
      const Matrix V = Random(p, X.cols(), 10 + p);
      Matrix C;
      space.Coefficients(V, &C);
      EXPECT_LT((C - V * U.transpose()).norm(), 1e-10 * (1.0 + C.norm())) << "levels " << levels << ", rows " << p;
      const Matrix E = Random(p, space.size(), 20 + p);
      Matrix out = Random(p, X.cols(), 30 + p);
      const Matrix expected = out + E * U;
      space.AddCorrection(E, out);
      EXPECT_LT((out - expected).norm(), 1e-10 * (1.0 + expected.norm())) << "levels " << levels << ", rows " << p;
    }
  }
}

TEST(CoarseSpaceTest, HatsSpanRigidMotionsAndPiecewiseLinearBends) {
  const Index n = 41, b = kD + 1;
  const Matrix X = RandomPoses(n, 2);
  // A translation of every pose weighted by f(s_k), s_k = -1..1 along the poses.
  auto translation = [&](auto f) {
    Matrix W = Matrix::Zero(1, X.cols());
    for (Index k = 0; k < n; ++k) W(0, k * b + kD) = f(2.0 * static_cast<double>(k) / (n - 1) - 1.0);
    return W;
  };
  const Matrix linear = translation([](double s) { return s; });
  const Matrix kink = translation([](double s) { return std::abs(s); });
  CoarseSpace two, three;
  two.Build(X, kD, 2);
  three.Build(X, kD, 3);
  // Rigid motions (X's rows, a constant translation) and linear bends are in both.
  for (const CoarseSpace* space : {&two, &three}) {
    EXPECT_LT(OutOfSpan(X, space->dense()), 1e-9);
    EXPECT_LT(OutOfSpan(translation([](double) { return 1.0; }), space->dense()), 1e-9);
    EXPECT_LT(OutOfSpan(linear, space->dense()), 1e-9);
  }
  // A kink at s = 0 is a node of three hats, not of two.
  EXPECT_LT(OutOfSpan(kink, three.dense()), 1e-9);
  EXPECT_GT(OutOfSpan(kink, two.dense()), 0.1);
}

TEST(CoarseSpaceTest, DependentHatsAreDropped) {
  // One pose: every hat is a multiple of the constant, so only the rigid motions remain (X's
  // rows and the translation: r + 1 at most, fewer where they are dependent).
  const Matrix X = RandomPoses(1, 3);
  CoarseSpace space;
  space.Build(X, kD, 4);
  EXPECT_LE(space.size(), kRank + 1);
  EXPECT_GE(space.size(), 1);
  const Matrix& U = space.dense();
  EXPECT_LT((U * U.transpose() - Matrix::Identity(U.rows(), U.rows())).norm(), 1e-9);
  EXPECT_LT(OutOfSpan(X, U), 1e-9);
}

}  // namespace
}  // namespace asapp
