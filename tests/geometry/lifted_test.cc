// Manifold properties of the lifted product (St(d, r) x R^r)^n (lifted.h): the invariants of
// manifold_properties.h on random trials, the block structure (Y blocks as in stiefel.h, p columns
// Euclidean), and the helpers that move between poses and lifted matrices.
#include "asapp/geometry/lifted.h"

#include <gtest/gtest.h>

#include <random>
#include <string>

#include "asapp/geometry/rotation.h"
#include "asapp/geometry/stiefel.h"
#include "geometry/geometry_test_util.h"
#include "geometry/manifold_properties.h"

namespace asapp {
namespace {

using testing::GaussianMatrix;
using testing::SeedLabel;

constexpr double kTolerance = 1e-12;
constexpr double kCoefficientTolerance = 1e-3;  // e(t)/t^2 against its limit, at t = 1e-4
constexpr int kTrials = 100;
constexpr Index kPoses = 5;
constexpr double kPi = 3.14159265358979323846;

struct LiftedShape {
  int d;
  int r;
};

std::string ShapeName(const ::testing::TestParamInfo<LiftedShape>& info) {
  return "d" + std::to_string(info.param.d) + "r" + std::to_string(info.param.r);
}

// Largest |Y_k^T V_k + V_k^T Y_k| entry over the Y blocks.
double LiftedTangentError(const Matrix& X, const Matrix& V, int d) {
  double err = 0.0;
  for (Index k = 0; k < NumLiftedPoses(X, d); ++k) {
    const Matrix S = X.middleCols(k * (d + 1), d).transpose() * V.middleCols(k * (d + 1), d);
    err = std::max(err, (S + S.transpose()).cwiseAbs().maxCoeff());
  }
  return err;
}

testing::ManifoldUnderTest LiftedManifold(int d, int r, Index n) {
  testing::ManifoldUnderTest m;
  m.name = "(St(" + std::to_string(d) + ", " + std::to_string(r) + ") x R^r)^" + std::to_string(n);
  m.random_point = [d, r, n](std::mt19937& rng) { return RandomLiftedPoint(r, d, n, rng); };
  m.project = [d](const Matrix& X, const Matrix& V) { return LiftedTangentProjection(X, V, d); };
  m.retract = [d](const Matrix& X, const Matrix& V) { return LiftedRetraction(X, V, d); };
  m.manifold_error = [d](const Matrix& X) { return LiftedStiefelError(X, d); };
  m.tangent_error = [d](const Matrix& X, const Matrix& V) { return LiftedTangentError(X, V, d); };
  m.random_tangent = [d](const Matrix& X, std::mt19937& rng) {
    return testing::RandomLiftedTangentByConstruction(X, d, rng);
  };
  return m;
}

// Only the p columns of M (the Y columns zeroed).
Matrix TranslationColumns(const Matrix& M, int d) {
  Matrix P = Matrix::Zero(M.rows(), M.cols());
  for (Index k = 0; k < NumLiftedPoses(M, d); ++k) P.col(k * (d + 1) + d) = M.col(k * (d + 1) + d);
  return P;
}

// The same manifold through the allocation-free in-place functions of lifted.h.
testing::ManifoldUnderTest LiftedManifoldInPlace(int d, int r, Index n) {
  testing::ManifoldUnderTest m = LiftedManifold(d, r, n);
  m.name += " (in place)";
  m.project = [d](const Matrix& X, const Matrix& V) {
    Matrix P = V;
    LiftedTangentProjectionInPlace(X, &P, d);
    return P;
  };
  m.retract = [d](const Matrix& X, const Matrix& V) {
    Matrix Z = X;
    LiftedRetractionInPlace(&Z, V, 1.0, d);
    return Z;
  };
  return m;
}

class LiftedProperties : public ::testing::TestWithParam<LiftedShape> {};

TEST_P(LiftedProperties, InvariantsHoldOnRandomTrials) {
  const auto [d, r] = GetParam();
  const testing::ManifoldUnderTest m = LiftedManifold(d, r, kPoses);
  for (int trial = 0; trial < kTrials; ++trial) {
    const unsigned seed = 100u + static_cast<unsigned>(trial);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    testing::ExpectManifoldInvariantsHold(m, rng);
  }
}

TEST_P(LiftedProperties, InvariantsHoldForTheInPlaceFunctions) {
  const auto [d, r] = GetParam();
  const testing::ManifoldUnderTest m = LiftedManifoldInPlace(d, r, kPoses);
  for (int trial = 0; trial < kTrials; ++trial) {
    const unsigned seed = 500u + static_cast<unsigned>(trial);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    testing::ExpectManifoldInvariantsHold(m, rng);
  }
}

TEST_P(LiftedProperties, InPlaceFunctionsAgreeWithTheAllocatingOnes) {
  const auto [d, r] = GetParam();
  for (int trial = 0; trial < kTrials; ++trial) {
    const unsigned seed = 600u + static_cast<unsigned>(trial);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    const Matrix X = RandomLiftedPoint(r, d, kPoses, rng);
    const Matrix A = GaussianMatrix(r, (d + 1) * kPoses, rng);
    Matrix P = A;
    LiftedTangentProjectionInPlace(X, &P, d);
    EXPECT_LE((P - LiftedTangentProjection(X, A, d)).norm(), kTolerance * A.norm());
    const Matrix V = RandomLiftedTangent(X, d, rng);
    for (double scale : {0.0, 1e-3, 0.05, -0.2, -0.5, 4.0}) {  // small ones take the Newton-Schulz path in 3D
      Matrix Z = X;
      LiftedRetractionInPlace(&Z, V, scale, d);
      EXPECT_LE((Z - LiftedRetraction(X, scale * V, d)).norm(), 1e2 * kTolerance * (1.0 + std::abs(scale)))
          << "scale " << scale;
    }
  }
}

TEST_P(LiftedProperties, ProjectionLeavesTranslationColumnsUntouched) {
  const auto [d, r] = GetParam();
  for (int trial = 0; trial < kTrials; ++trial) {
    const unsigned seed = 200u + static_cast<unsigned>(trial);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    const Matrix X = RandomLiftedPoint(r, d, kPoses, rng);
    const Matrix V = GaussianMatrix(r, (d + 1) * kPoses, rng);
    const Matrix P = LiftedTangentProjection(X, V, d);
    EXPECT_EQ((TranslationColumns(P, d) - TranslationColumns(V, d)).norm(), 0.0);
    for (Index k = 0; k < kPoses; ++k) {
      const Index c = k * (d + 1);
      EXPECT_LE((P.middleCols(c, d) - StiefelTangentProjection(X.middleCols(c, d), V.middleCols(c, d))).norm(),
                kTolerance)
          << "Y block " << k << " differs from the Stiefel projection";
    }
  }
}

TEST_P(LiftedProperties, RetractionIsPolarOnBlocksAndAdditionOnTranslations) {
  const auto [d, r] = GetParam();
  for (int trial = 0; trial < kTrials; ++trial) {
    const unsigned seed = 300u + static_cast<unsigned>(trial);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    const Matrix X = RandomLiftedPoint(r, d, kPoses, rng);
    const Matrix V = 3.0 * RandomLiftedTangent(X, d, rng);
    const Matrix Z = LiftedRetraction(X, V, d);
    EXPECT_EQ((TranslationColumns(Z, d) - TranslationColumns(X + V, d)).norm(), 0.0);
    for (Index k = 0; k < kPoses; ++k) {
      const Index c = k * (d + 1);
      EXPECT_LE((Z.middleCols(c, d) - StiefelRetraction(X.middleCols(c, d), V.middleCols(c, d))).norm(),
                kTolerance)
          << "Y block " << k << " differs from the Stiefel retraction";
    }
  }
}

// e(t)/t^2 tends to the norm of the stacked second-order terms (1/2) Y_k V_k^T V_k.
TEST_P(LiftedProperties, RetractionErrorHasTheBlockwiseSecondOrderCoefficient) {
  const auto [d, r] = GetParam();
  for (int trial = 0; trial < kTrials; ++trial) {
    const unsigned seed = 400u + static_cast<unsigned>(trial);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    const Matrix X = RandomLiftedPoint(r, d, kPoses, rng);
    Matrix V = RandomLiftedTangent(X, d, rng);
    V /= V.norm();
    double limit_sq = 0.0;
    for (Index k = 0; k < kPoses; ++k) {
      const Matrix Vk = V.middleCols(k * (d + 1), d);
      limit_sq += 0.25 * (Vk.transpose() * Vk).squaredNorm();
    }
    const double t = 1e-4;
    const double ratio = (LiftedRetraction(X, t * V, d) - (X + t * V)).norm() / (t * t);
    EXPECT_NEAR(ratio, std::sqrt(limit_sq), kCoefficientTolerance * std::sqrt(limit_sq));
  }
}

TEST_P(LiftedProperties, RandomHelpersGivePointsAndTangents) {
  const auto [d, r] = GetParam();
  std::mt19937 rng(17);
  SCOPED_TRACE(SeedLabel(17));
  for (int trial = 0; trial < kTrials; ++trial) {
    const Matrix X = RandomLiftedPoint(r, d, kPoses, rng);
    ASSERT_EQ(X.rows(), r);
    ASSERT_EQ(X.cols(), (d + 1) * kPoses);
    EXPECT_EQ(NumLiftedPoses(X, d), kPoses);
    EXPECT_LE(LiftedStiefelError(X, d), kTolerance);
    const Matrix V = RandomLiftedTangent(X, d, rng);
    EXPECT_LE(LiftedTangentError(X, V, d), kTolerance * V.norm());
    EXPECT_GT(TranslationColumns(V, d).norm(), 0.0) << "tangent has no translation part";
  }
}

TEST_P(LiftedProperties, ProjectToLiftedKeepsPointsAndTranslations) {
  const auto [d, r] = GetParam();
  std::mt19937 rng(18);
  SCOPED_TRACE(SeedLabel(18));
  for (int trial = 0; trial < kTrials; ++trial) {
    const Matrix X = RandomLiftedPoint(r, d, kPoses, rng);
    EXPECT_LE((ProjectToLifted(X, d) - X).norm(), kTolerance);
    const Matrix M = GaussianMatrix(r, (d + 1) * kPoses, rng);
    const Matrix P = ProjectToLifted(M, d);
    EXPECT_LE(LiftedStiefelError(P, d), kTolerance);
    EXPECT_EQ((TranslationColumns(P, d) - TranslationColumns(M, d)).norm(), 0.0);
  }
}

// Fixed points: identity blocks and rotations by pi, with zero and large translations.
TEST_P(LiftedProperties, InvariantsHoldAtIdentityAndRotationsByPi) {
  const auto [d, r] = GetParam();
  Matrix Rpi = d == 2 ? Rotation2D(kPi) : Matrix(Matrix::Identity(3, 3));
  if (d == 3) Rpi(0, 0) = Rpi(1, 1) = -1.0;
  Matrix X = Matrix::Zero(r, (d + 1) * 3);
  X.middleCols(0, d) = Matrix::Identity(r, d);
  X.block(0, d + 1, d, d) = Rpi;
  X.block(0, 2 * (d + 1), d, d) = Rpi;
  X(r - 1, 2 * (d + 1) + d) = 1e6;
  ASSERT_LE(LiftedStiefelError(X, d), kTolerance);
  std::mt19937 rng(19);
  SCOPED_TRACE(SeedLabel(19));
  const testing::ManifoldUnderTest m = LiftedManifold(d, r, 3);
  const Matrix v = testing::RandomUnitTangent(m, X, rng);
  const Matrix w = testing::RandomUnitTangent(m, X, rng);
  const Matrix ambient = GaussianMatrix(X.rows(), X.cols(), rng);
  testing::ExpectRetractionAtZeroIsIdentity(m, X);
  testing::ExpectRetractionStaysOnManifold(m, X, 1e3 * v);
  testing::ExpectFirstOrderAgreement(m, X, v);
  testing::ExpectProjectionIdempotent(m, X, ambient);
  testing::ExpectProjectionIsTangent(m, X, ambient);
  testing::ExpectProjectionIsOrthogonal(m, X, ambient, w);
}

TEST_P(LiftedProperties, LiftPosesIsTheLiftTimesThePoseMatrix) {
  const auto [d, r] = GetParam();
  std::mt19937 rng(20);
  SCOPED_TRACE(SeedLabel(20));
  const Poses poses = testing::RandomPoses(d, 6, rng, 3.0);
  const Matrix L = RandomLift(r, d, rng);
  EXPECT_LE(StiefelError(L), kTolerance);
  const Matrix T = PosesToMatrix(poses);
  ASSERT_EQ(T.rows(), d);
  const Matrix X = LiftPoses(poses, L);
  EXPECT_LE((X - L * T).norm(), kTolerance * T.norm());
  EXPECT_LE(LiftedStiefelError(X, d), kTolerance);
  const Poses back = MatrixToPoses(T, d);
  ASSERT_EQ(back.size(), poses.size());
  EXPECT_EQ(testing::MaxPoseDifference(back, poses), 0.0);
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const Index c = static_cast<Index>(k) * (d + 1);
    EXPECT_EQ((T.middleCols(c, d) - poses[k].R).norm(), 0.0) << "pose " << k;
    EXPECT_EQ((T.col(c + d) - poses[k].t).norm(), 0.0) << "pose " << k;
  }
}

INSTANTIATE_TEST_SUITE_P(AllShapes, LiftedProperties,
                         ::testing::Values(LiftedShape{2, 2}, LiftedShape{2, 5}, LiftedShape{3, 3},
                                           LiftedShape{3, 5}),
                         ShapeName);

}  // namespace
}  // namespace asapp
