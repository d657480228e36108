// Manifold properties of St(d, r) (stiefel.h): seeded random trials for every (d, r) the solver
// uses, plus fixed cases (identity, a rotation by pi, near-degenerate inputs).
#include "asapp/geometry/stiefel.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "asapp/geometry/rotation.h"
#include "geometry/geometry_test_util.h"
#include "geometry/manifold_properties.h"

namespace asapp {
namespace {

using testing::GaussianMatrix;
using testing::Inner;
using testing::SeedLabel;

constexpr double kTolerance = 1e-12;        // algebraic identities
constexpr double kCoefficientTolerance = 1e-3;  // e(t)/t^2 against its limit, at t = 1e-4
constexpr int kTrials = 200;
constexpr double kPi = 3.14159265358979323846;

struct StiefelShape {
  int d;
  int r;
};

std::string ShapeName(const ::testing::TestParamInfo<StiefelShape>& info) {
  return "d" + std::to_string(info.param.d) + "r" + std::to_string(info.param.r);
}

testing::ManifoldUnderTest StiefelManifold(int d, int r) {
  testing::ManifoldUnderTest m;
  m.name = "St(" + std::to_string(d) + ", " + std::to_string(r) + ")";
  m.random_point = [d, r](std::mt19937& rng) { return RandomStiefel(r, d, rng); };
  m.project = [](const Matrix& Y, const Matrix& V) { return StiefelTangentProjection(Y, V); };
  m.retract = [](const Matrix& Y, const Matrix& V) { return StiefelRetraction(Y, V); };
  m.manifold_error = [](const Matrix& Y) { return StiefelError(Y); };
  m.tangent_error = [](const Matrix& Y, const Matrix& V) {
    const Matrix S = Y.transpose() * V;
    return (S + S.transpose()).cwiseAbs().maxCoeff();
  };
  m.random_tangent = [](const Matrix& Y, std::mt19937& rng) {
    return testing::RandomStiefelTangentByConstruction(Y, rng);
  };
  return m;
}

// The r x d matrix with `top` (d x d) in its first d rows and zeros below.
Matrix Embed(const Matrix& top, int r) {
  Matrix Y = Matrix::Zero(r, top.cols());
  Y.topRows(top.rows()) = top;
  return Y;
}

class StiefelProperties : public ::testing::TestWithParam<StiefelShape> {};

TEST_P(StiefelProperties, InvariantsHoldOnRandomTrials) {
  const auto [d, r] = GetParam();
  const testing::ManifoldUnderTest m = StiefelManifold(d, r);
  for (int trial = 0; trial < kTrials; ++trial) {
    const unsigned seed = 1000u + static_cast<unsigned>(trial);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    testing::ExpectManifoldInvariantsHold(m, rng);
  }
}

TEST_P(StiefelProperties, RandomStiefelHasOrthonormalColumns) {
  const auto [d, r] = GetParam();
  std::mt19937 rng(7);
  SCOPED_TRACE(SeedLabel(7));
  for (int trial = 0; trial < kTrials; ++trial) {
    const Matrix Y = RandomStiefel(r, d, rng);
    ASSERT_EQ(Y.rows(), r);
    ASSERT_EQ(Y.cols(), d);
    EXPECT_LE((Y.transpose() * Y - Matrix::Identity(d, d)).norm(), kTolerance);
  }
}

// Polar retraction: Retr(Y, tV) = (Y + tV)(I + t^2 V^T V)^{-1/2} = Y + tV - (t^2/2) Y V^T V + O(t^3),
// so e(t)/t^2 tends to ||V^T V||_F / 2 exactly.
TEST_P(StiefelProperties, RetractionErrorHasTheSecondOrderCoefficientOfThePolarFactor) {
  const auto [d, r] = GetParam();
  for (int trial = 0; trial < kTrials; ++trial) {
    const unsigned seed = 2000u + static_cast<unsigned>(trial);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    const Matrix Y = RandomStiefel(r, d, rng);
    Matrix V = StiefelTangentProjection(Y, GaussianMatrix(r, d, rng));
    V /= V.norm();
    const double t = 1e-4;
    const double ratio = (StiefelRetraction(Y, t * V) - (Y + t * V)).norm() / (t * t);
    const double limit = 0.5 * (V.transpose() * V).norm();
    EXPECT_NEAR(ratio, limit, kCoefficientTolerance * limit);
  }
}

// The residual of the projection lies in the normal space { Y S : S symmetric }.
TEST_P(StiefelProperties, ProjectionResidualIsYTimesSymmetricMatrix) {
  const auto [d, r] = GetParam();
  for (int trial = 0; trial < kTrials; ++trial) {
    const unsigned seed = 3000u + static_cast<unsigned>(trial);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    const Matrix Y = RandomStiefel(r, d, rng);
    const Matrix V = GaussianMatrix(r, d, rng);
    const Matrix N = V - StiefelTangentProjection(Y, V);
    const Matrix S = Y.transpose() * N;
    EXPECT_LE((Y * S - N).norm(), kTolerance * V.norm()) << "residual leaves span(Y)";
    EXPECT_LE((S - S.transpose()).norm(), kTolerance * V.norm()) << "Y^T residual not symmetric";
  }
}

TEST_P(StiefelProperties, ProjectToStiefelIsThePolarFactor) {
  const auto [d, r] = GetParam();
  for (int trial = 0; trial < kTrials; ++trial) {
    const unsigned seed = 5000u + static_cast<unsigned>(trial);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    const Matrix Y = RandomStiefel(r, d, rng);
    EXPECT_LE((ProjectToStiefel(Y) - Y).norm(), kTolerance) << "not the identity on St(d, r)";
    // Y P with P symmetric positive definite has polar factor Y.
    const Matrix B = GaussianMatrix(d, d, rng);
    const Matrix P = B * B.transpose() + 0.5 * Matrix::Identity(d, d);
    EXPECT_LE((ProjectToStiefel(Y * P) - Y).norm(), 1e3 * kTolerance) << "wrong polar factor of Y P";
  }
}

// For r = d, St(d, d) = O(d) has two components; a retraction cannot jump between them.
TEST(StiefelRetraction, KeepsTheDeterminantSignWhenSquare) {
  for (int d : {2, 3}) {
    for (int trial = 0; trial < kTrials; ++trial) {
      const unsigned seed = 6000u + static_cast<unsigned>(trial);
      SCOPED_TRACE(SeedLabel(seed) + ", d = " + std::to_string(d));
      std::mt19937 rng(seed);
      const Matrix Y = RandomStiefel(d, d, rng);
      const Matrix V = 10.0 * StiefelTangentProjection(Y, GaussianMatrix(d, d, rng));
      EXPECT_NEAR(StiefelRetraction(Y, V).determinant(), Y.determinant(), kTolerance);
    }
  }
}

// At the identity of SO(2), Retr(I, a J) = polar(I + a J) = Rotation2D(atan a): a closed form.
TEST(StiefelRetraction, MatchesClosedFormAtTheIdentityIn2D) {
  Matrix J(2, 2);
  J << 0.0, -1.0, 1.0, 0.0;
  for (double a : {-20.0, -1.0, -1e-3, 0.0, 1e-8, 0.5, 3.0, 1e6}) {
    SCOPED_TRACE("a = " + std::to_string(a));
    const Matrix Y = StiefelRetraction(Matrix::Identity(2, 2), a * J);
    EXPECT_LE((Y - Rotation2D(std::atan(a))).norm(), kTolerance);
  }
}

// A rotation by pi (2D: -I; 3D: diag(1, -1, -1)), embedded in r rows: all invariants, and the
// retraction along Y Omega equals Y times the retraction at the identity.
TEST(StiefelRetraction, BehavesAtRotationsByPi) {
  Matrix Rpi2 = Rotation2D(kPi);
  Matrix Rpi3 = Matrix::Identity(3, 3);
  Rpi3(1, 1) = Rpi3(2, 2) = -1.0;
  std::mt19937 rng(11);
  SCOPED_TRACE(SeedLabel(11));
  for (const Matrix& R : {Rpi2, Rpi3}) {
    const int d = static_cast<int>(R.rows());
    for (int r : {d, 5}) {
      SCOPED_TRACE("d = " + std::to_string(d) + ", r = " + std::to_string(r));
      const Matrix Y = Embed(R, r);
      const testing::ManifoldUnderTest m = StiefelManifold(d, r);
      const Matrix v = testing::RandomUnitTangent(m, Y, rng);
      const Matrix w = testing::RandomUnitTangent(m, Y, rng);
      testing::ExpectRetractionAtZeroIsIdentity(m, Y);
      testing::ExpectRetractionStaysOnManifold(m, Y, 50.0 * v);
      testing::ExpectFirstOrderAgreement(m, Y, v);
      testing::ExpectProjectionIsTangent(m, Y, GaussianMatrix(r, d, rng));
      testing::ExpectProjectionIsOrthogonal(m, Y, GaussianMatrix(r, d, rng), w);
      const Matrix A = GaussianMatrix(d, d, rng);
      const Matrix Omega = A - A.transpose();
      const Matrix expected = Embed(R * StiefelRetraction(Matrix::Identity(d, d), Omega), r);
      EXPECT_LE((StiefelRetraction(Y, Y * Omega) - expected).norm(), kTolerance);
    }
  }
}

TEST(StiefelRetraction, HandlesIdentityAndExtremeStepLengths) {
  std::mt19937 rng(12);
  SCOPED_TRACE(SeedLabel(12));
  for (int d : {2, 3}) {
    for (int r : {d, 5}) {
      SCOPED_TRACE("d = " + std::to_string(d) + ", r = " + std::to_string(r));
      const Matrix I = Matrix::Identity(r, d);
      const testing::ManifoldUnderTest m = StiefelManifold(d, r);
      testing::ExpectManifoldInvariantsHold(m, rng);
      const Matrix v = testing::RandomUnitTangent(m, I, rng);
      testing::ExpectFirstOrderAgreement(m, I, v);
      for (double length : {1e-14, 1e-8, 1e4, 1e8}) {
        const Matrix Y = StiefelRetraction(I, length * v);
        EXPECT_LE(StiefelError(Y), kTolerance) << "step length " << length;
      }
      EXPECT_LE((StiefelRetraction(I, 1e-14 * v) - I).norm(), kTolerance);
    }
  }
}

// Nearly rank-deficient input (two columns almost parallel): the projection still returns an
// orthonormal matrix, and it is still the maximiser of <Y, M> over St(d, r).
TEST(ProjectToStiefel, StaysOrthonormalForNearlyRankDeficientInput) {
  std::mt19937 rng(13);
  SCOPED_TRACE(SeedLabel(13));
  for (int d : {2, 3}) {
    for (int r : {d, 5}) {
      for (double gap : {1e-4, 1e-8, 1e-12}) {
        SCOPED_TRACE("d = " + std::to_string(d) + ", r = " + std::to_string(r) + ", gap = " +
                     std::to_string(gap));
        Matrix M = GaussianMatrix(r, d, rng);
        M.col(1) = M.col(0) + gap * GaussianMatrix(r, 1, rng).col(0);
        const Matrix Y = ProjectToStiefel(M);
        EXPECT_LE(StiefelError(Y), kTolerance);
        // The polar factor maximises <Y, M> over St(d, r): no random point does better.
        for (int k = 0; k < 20; ++k) EXPECT_GE(Inner(Y, M), Inner(RandomStiefel(r, d, rng), M) - kTolerance);
      }
    }
  }
}

TEST(StiefelError, MeasuresTheLargestDeviationOfTheGramMatrix) {
  std::mt19937 rng(14);
  SCOPED_TRACE(SeedLabel(14));
  const Matrix Y = RandomStiefel(5, 3, rng);
  EXPECT_LE(StiefelError(Y), kTolerance);
  EXPECT_NEAR(StiefelError(2.0 * Y), 3.0, kTolerance);  // (2Y)^T (2Y) - I = 3 I
  Matrix Z = Y;
  Z.col(0) *= 1.0 + 1e-6;  // (1 + 1e-6)^2 - 1
  EXPECT_NEAR(StiefelError(Z), 2e-6 + 1e-12, kTolerance);
}

INSTANTIATE_TEST_SUITE_P(AllShapes, StiefelProperties,
                         ::testing::Values(StiefelShape{2, 2}, StiefelShape{2, 5}, StiefelShape{3, 3},
                                           StiefelShape{3, 5}),
                         ShapeName);

}  // namespace
}  // namespace asapp
