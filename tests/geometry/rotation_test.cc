// SO(d) helpers (rotation.h): projection onto SO(d) and O(d), 2D angles, quaternions, geodesic angle.
#include "asapp/geometry/rotation.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "geometry/geometry_test_util.h"

namespace asapp {
namespace {

using testing::GaussianMatrix;
using testing::RandomRotation;
using testing::SeedLabel;

constexpr double kTolerance = 1e-12;
constexpr double kAngleTolerance = 1e-12;  // radians, for angles computed by atan2
constexpr double kLooseTolerance = 1e-9;   // entries that pass through an SVD of a perturbed matrix
constexpr int kTrials = 500;
constexpr double kPi = 3.14159265358979323846;

bool IsRotation(const Matrix& R, double tol) {
  const Index d = R.rows();
  return (R.transpose() * R - Matrix::Identity(d, d)).norm() <= tol && std::abs(R.determinant() - 1.0) <= tol;
}

TEST(ProjectToSO, ReturnsRotationsWithDeterminantOne) {
  for (int d : {2, 3}) {
    for (int trial = 0; trial < kTrials; ++trial) {
      const unsigned seed = 10u + static_cast<unsigned>(trial);
      SCOPED_TRACE(SeedLabel(seed) + ", d = " + std::to_string(d));
      std::mt19937 rng(seed);
      const Matrix M = GaussianMatrix(d, d, rng);
      EXPECT_TRUE(IsRotation(ProjectToSO(M), kTolerance)) << "input det " << M.determinant();
    }
  }
}

TEST(ProjectToSO, IsTheIdentityOnRotations) {
  for (int d : {2, 3}) {
    for (int trial = 0; trial < kTrials; ++trial) {
      const unsigned seed = 20u + static_cast<unsigned>(trial);
      SCOPED_TRACE(SeedLabel(seed) + ", d = " + std::to_string(d));
      std::mt19937 rng(seed);
      const Matrix R = RandomRotation(d, rng);
      EXPECT_LE((ProjectToSO(R) - R).norm(), kTolerance);
      // R P with P symmetric positive definite: the nearest rotation is R.
      const Matrix B = GaussianMatrix(d, d, rng);
      const Matrix P = B * B.transpose() + 0.1 * Matrix::Identity(d, d);
      EXPECT_LE((ProjectToSO(R * P) - R).norm(), kLooseTolerance);
    }
  }
  EXPECT_LE((ProjectToSO(Matrix::Identity(3, 3)) - Matrix::Identity(3, 3)).norm(), kTolerance);
}

// The nearest rotation beats every other rotation in the Frobenius distance, also for reflections.
TEST(ProjectToSO, IsNearerThanRandomRotations) {
  std::mt19937 rng(30);
  SCOPED_TRACE(SeedLabel(30));
  for (int d : {2, 3}) {
    for (int trial = 0; trial < 50; ++trial) {
      Matrix M = GaussianMatrix(d, d, rng);
      if (trial % 2 == 0 && M.determinant() > 0) M.col(0) *= -1.0;  // half of them reflections
      const double best = (ProjectToSO(M) - M).norm();
      for (int k = 0; k < 50; ++k) EXPECT_LE(best, (RandomRotation(d, rng) - M).norm() + kTolerance);
    }
  }
}

TEST(ProjectToSO, MapsAReflectionToARotation) {
  Matrix F = Matrix::Identity(3, 3);
  F(2, 2) = -1.0;
  const Matrix R = ProjectToSO(F);
  EXPECT_TRUE(IsRotation(R, kTolerance));
  Matrix F2(2, 2);
  F2 << 1.0, 0.0, 0.0, -1.0;
  EXPECT_TRUE(IsRotation(ProjectToSO(F2), kTolerance));
}

TEST(ProjectToO, ReturnsTheNearestOrthogonalMatrixKeepingReflections) {
  std::mt19937 rng(40);
  SCOPED_TRACE(SeedLabel(40));
  for (int d : {2, 3}) {
    for (int trial = 0; trial < kTrials; ++trial) {
      const Matrix M = GaussianMatrix(d, d, rng);
      const Matrix O = ProjectToO(M);
      EXPECT_LE((O.transpose() * O - Matrix::Identity(d, d)).norm(), kTolerance);
      EXPECT_GT(O.determinant() * M.determinant(), 0.0) << "polar factor changed the orientation";
      EXPECT_LE((ProjectToO(O) - O).norm(), kTolerance);
    }
  }
}

TEST(Rotation2D, IsARotationByTheAngleAndComposesByAddition) {
  std::mt19937 rng(50);
  SCOPED_TRACE(SeedLabel(50));
  std::uniform_real_distribution<double> angle(-10.0, 10.0);
  for (int trial = 0; trial < kTrials; ++trial) {
    const double a = angle(rng), b = angle(rng);
    EXPECT_TRUE(IsRotation(Rotation2D(a), kTolerance));
    EXPECT_LE((Rotation2D(a) * Rotation2D(b) - Rotation2D(a + b)).norm(), 1e-11);
  }
  Eigen::Vector2d e1(1.0, 0.0);
  const Eigen::Vector2d quarter = Rotation2D(kPi / 2) * e1;
  EXPECT_NEAR(quarter(0), 0.0, kTolerance);
  EXPECT_NEAR(quarter(1), 1.0, kTolerance);  // counter-clockwise
}

TEST(Angle2D, InvertsRotation2DOnThePrincipalRange) {
  std::mt19937 rng(60);
  SCOPED_TRACE(SeedLabel(60));
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  for (int trial = 0; trial < kTrials; ++trial) {
    const double a = angle(rng);
    EXPECT_NEAR(Angle2D(Rotation2D(a)), a, kAngleTolerance);
  }
  for (double a : {0.0, 1e-12, -1e-12, kPi / 2, -kPi / 2, kPi - 1e-9, -kPi + 1e-9}) {
    EXPECT_NEAR(Angle2D(Rotation2D(a)), a, kAngleTolerance) << "a = " << a;
  }
  EXPECT_NEAR(Angle2D(Rotation2D(2 * kPi + 0.25)), 0.25, kAngleTolerance) << "not wrapped";
  EXPECT_NEAR(Angle2D(Rotation2D(-3 * kPi / 2)), kPi / 2, kAngleTolerance) << "not wrapped";
}

// The range is (-pi, pi]: a rotation by pi gives +pi, also when its sine entry is a negative zero
// (as in -I, the rotation by pi written as a negated identity).
TEST(Angle2D, ReturnsPlusPiForRotationsByPi) {
  Matrix R(2, 2);
  R << -1.0, 0.0, 0.0, -1.0;
  EXPECT_DOUBLE_EQ(Angle2D(R), kPi);
  const Matrix minus_identity = -Matrix::Identity(2, 2);
  EXPECT_DOUBLE_EQ(Angle2D(minus_identity), kPi);
  EXPECT_NEAR(Angle2D(Rotation2D(kPi)), kPi, kAngleTolerance);
}

TEST(Quaternion, RoundTripsThroughRotations) {
  for (int trial = 0; trial < kTrials; ++trial) {
    const unsigned seed = 70u + static_cast<unsigned>(trial);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    const Matrix R = RandomRotation(3, rng);
    const Eigen::Quaterniond q = QuaternionFromRotation(R);
    EXPECT_NEAR(q.norm(), 1.0, kTolerance);
    EXPECT_GE(q.w(), 0.0);
    EXPECT_LE((RotationFromQuaternion(q) - R).norm(), kTolerance);
    // From a quaternion: the same rotation, and q or -q (the sign is fixed by w >= 0).
    const Eigen::Vector4d c = GaussianMatrix(4, 1, rng).col(0);
    const Eigen::Quaterniond p(c(3), c(0), c(1), c(2));
    const Eigen::Quaterniond back = QuaternionFromRotation(RotationFromQuaternion(p));
    const Eigen::Vector4d unit = p.normalized().coeffs() * (p.w() < 0 ? -1.0 : 1.0);
    EXPECT_LE((back.coeffs() - unit).norm(), 1e-11);
  }
}

// g2o order and Hamilton convention: (qx, qy, qz, qw) = (0, 0, sin(a/2), cos(a/2)) is a rotation by
// a about z, counter-clockwise.
TEST(Quaternion, FollowsHamiltonConvention) {
  const double a = 0.7;
  const Eigen::Quaterniond q(std::cos(a / 2), 0.0, 0.0, std::sin(a / 2));
  Matrix expected = Matrix::Identity(3, 3);
  expected.topLeftCorner(2, 2) = Rotation2D(a);
  EXPECT_LE((RotationFromQuaternion(q) - expected).norm(), kTolerance);
}

TEST(Quaternion, NormalisesNonUnitInput) {
  const Eigen::Quaterniond q(2.0, 0.0, 0.0, 0.0);
  EXPECT_LE((RotationFromQuaternion(q) - Matrix::Identity(3, 3)).norm(), kTolerance);
  const Eigen::Quaterniond p(0.9, 0.1, -0.3, 0.2);  // norm != 1
  EXPECT_TRUE(IsRotation(RotationFromQuaternion(p), kTolerance));
  EXPECT_LE((RotationFromQuaternion(p) - p.normalized().toRotationMatrix()).norm(), kTolerance);
}

// Any finite non-zero quaternion normalises, however large or small its components: a plain
// q.norm() overflows to inf above ~1e154 (and underflows to 0 for denormal components).
TEST(Quaternion, NormalisesWithoutOverflowOrUnderflow) {
  const double a = 0.7;
  const Eigen::Quaterniond rotation_z(std::cos(a / 2), 0.0, 0.0, std::sin(a / 2));
  for (double scale : {1e300, 1.7e308, 1e160, 1e-160, 1e-300, 1e-320}) {
    const Eigen::Quaterniond q(rotation_z.coeffs() * scale);
    Eigen::Quaterniond unit;
    double norm = 0.0;
    ASSERT_TRUE(NormalizeQuaternion(q, &unit, &norm)) << "scale " << scale;
    // Denormal components keep only a few significant digits.
    const double tol = scale < 1e-307 ? 1e-3 : kTolerance;
    EXPECT_LE((unit.coeffs() - rotation_z.coeffs()).norm(), tol) << "scale " << scale;
    EXPECT_NEAR(unit.norm(), 1.0, kTolerance) << "scale " << scale;
    EXPECT_LE(std::abs(norm / scale - 1.0), tol) << "scale " << scale;
    EXPECT_TRUE(IsRotation(RotationFromQuaternion(q), kTolerance)) << "scale " << scale;
  }
  // A component at the largest double: the norm itself is beyond the range and reported as inf.
  Eigen::Quaterniond unit;
  double norm = 0.0;
  ASSERT_TRUE(NormalizeQuaternion(Eigen::Quaterniond(1.7e308, 1.7e308, 0.0, 0.0), &unit, &norm));
  EXPECT_NEAR(unit.w(), std::sqrt(0.5), kTolerance);
  EXPECT_EQ(norm, std::numeric_limits<double>::infinity());
}

// In the normal range the result is exactly Eigen's normalized(), so reading a g2o file gives
// the same bits (and costs) as before the overflow-safe path existed.
TEST(Quaternion, OrdinaryQuaternionsNormaliseExactlyAsEigenDoes) {
  std::mt19937 rng(90);
  SCOPED_TRACE(SeedLabel(90));
  for (int trial = 0; trial < kTrials; ++trial) {
    const Eigen::Vector4d c = GaussianMatrix(4, 1, rng).col(0) * std::pow(10.0, trial % 21 - 10);
    const Eigen::Quaterniond q(c(3), c(0), c(1), c(2));
    Eigen::Quaterniond unit;
    ASSERT_TRUE(NormalizeQuaternion(q, &unit));
    EXPECT_EQ(unit.coeffs(), q.normalized().coeffs()) << q.coeffs().transpose();
  }
}

TEST(Quaternion, ZeroOrNonFiniteDoesNotNormalise) {
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  const Eigen::Quaterniond untouched(0.5, 0.5, 0.5, 0.5);
  for (const Eigen::Quaterniond& q : {Eigen::Quaterniond(0, 0, 0, 0), Eigen::Quaterniond(-0.0, 0, -0.0, 0),
                                      Eigen::Quaterniond(1, inf, 0, 0), Eigen::Quaterniond(nan, 0, 0, 1),
                                      Eigen::Quaterniond(1, 0, -inf, 0)}) {
    Eigen::Quaterniond unit = untouched;
    EXPECT_FALSE(NormalizeQuaternion(q, &unit)) << q.coeffs().transpose();
    EXPECT_EQ(unit.coeffs(), untouched.coeffs()) << "left alone on failure";
  }
}

// Rotations by (nearly) pi have w near 0: the round trip must still give the same rotation, with
// w >= 0 and the axis recovered up to the sign that the w >= 0 convention chooses.
TEST(Quaternion, RoundTripsNearRotationsByPi) {
  std::mt19937 rng(80);
  SCOPED_TRACE(SeedLabel(80));
  for (double w : {0.0, 1e-12, -1e-12, 1e-8, -1e-6}) {
    for (int trial = 0; trial < 20; ++trial) {
      Eigen::Vector3d axis = GaussianMatrix(3, 1, rng).col(0);
      axis *= std::sqrt(1.0 - w * w) / axis.norm();
      const Eigen::Quaterniond q(w, axis(0), axis(1), axis(2));
      const Matrix R = RotationFromQuaternion(q);
      EXPECT_TRUE(IsRotation(R, kTolerance));
      const Eigen::Quaterniond back = QuaternionFromRotation(R);
      EXPECT_GE(back.w(), 0.0) << "w = " << w;
      EXPECT_LE((RotationFromQuaternion(back) - R).norm(), kTolerance) << "w = " << w;
      const double same = (back.coeffs() - q.coeffs()).norm(), flipped = (back.coeffs() + q.coeffs()).norm();
      EXPECT_LE(std::min(same, flipped), kLooseTolerance) << "w = " << w;
    }
  }
  // The identity and the rotation by pi about x, exactly.
  EXPECT_LE((QuaternionFromRotation(Matrix::Identity(3, 3)).coeffs() - Eigen::Vector4d(0, 0, 0, 1)).norm(),
            kTolerance);
  Matrix Rx = Matrix::Identity(3, 3);
  Rx(1, 1) = Rx(2, 2) = -1.0;
  const Eigen::Quaterniond qx = QuaternionFromRotation(Rx);
  EXPECT_NEAR(std::abs(qx.x()), 1.0, kTolerance);
  EXPECT_NEAR(qx.w(), 0.0, kTolerance);
}

TEST(GeodesicAngle, MatchesKnownAnglesIn2D) {
  std::mt19937 rng(90);
  SCOPED_TRACE(SeedLabel(90));
  std::uniform_real_distribution<double> base(-kPi, kPi);
  for (double theta : {0.0, 1e-10, 0.1, -0.7, kPi / 2, kPi - 1e-7, kPi}) {
    const double a = base(rng);
    EXPECT_NEAR(GeodesicAngle(Rotation2D(a), Rotation2D(a + theta)), std::abs(theta), kAngleTolerance * 10)
        << "theta = " << theta;
  }
  EXPECT_NEAR(GeodesicAngle(Rotation2D(0.0), Rotation2D(3 * kPi / 2)), kPi / 2, kAngleTolerance);
}

TEST(GeodesicAngle, MatchesKnownAnglesIn3D) {
  for (int trial = 0; trial < 50; ++trial) {
    const unsigned seed = 100u + static_cast<unsigned>(trial);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    const Matrix R1 = RandomRotation(3, rng);
    const Eigen::Vector3d axis = GaussianMatrix(3, 1, rng).col(0).normalized();
    for (double theta : {0.0, 1e-9, 1e-4, 0.3, kPi / 2, 2.5, kPi - 1e-6, kPi}) {
      const Matrix R2 = R1 * Eigen::AngleAxisd(theta, axis).toRotationMatrix();
      const double angle = GeodesicAngle(R1, R2);
      // Relative accuracy for small angles, absolute elsewhere.
      EXPECT_NEAR(angle, theta, 1e-12 + 1e-6 * theta) << "theta = " << theta;
      EXPECT_NEAR(GeodesicAngle(R2, R1), angle, kAngleTolerance) << "not symmetric";
    }
  }
}

TEST(GeodesicAngle, IsInvariantUnderCommonRotations) {
  std::mt19937 rng(110);
  SCOPED_TRACE(SeedLabel(110));
  for (int d : {2, 3}) {
    for (int trial = 0; trial < kTrials; ++trial) {
      const Matrix R1 = RandomRotation(d, rng), R2 = RandomRotation(d, rng), Q = RandomRotation(d, rng);
      const double angle = GeodesicAngle(R1, R2);
      EXPECT_GE(angle, 0.0);
      EXPECT_LE(angle, kPi + kAngleTolerance);
      EXPECT_NEAR(GeodesicAngle(Q * R1, Q * R2), angle, 1e-9);
      EXPECT_NEAR(GeodesicAngle(R1 * Q, R2 * Q), angle, 1e-9);
      // Chordal and geodesic distances agree: ||R1 - R2||_F^2 = 4 (1 - cos angle) per rotation plane.
      EXPECT_NEAR((R1 - R2).squaredNorm(), 4.0 * (1.0 - std::cos(angle)), 1e-9);
    }
  }
}

}  // namespace
}  // namespace asapp
