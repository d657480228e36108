// One set of manifold invariants, applied to every manifold the solver uses (St(d, r) and the lifted
// product (St(d, r) x R^r)^n). A manifold is described by a ManifoldUnderTest: how to draw a point,
// project onto its tangent space, retract, and measure how far a point or a vector is from being
// valid. Each Expect* function checks one invariant at one point and reports with gtest EXPECTs.
#ifndef ASAPP_TESTS_GEOMETRY_MANIFOLD_PROPERTIES_H_
#define ASAPP_TESTS_GEOMETRY_MANIFOLD_PROPERTIES_H_

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <random>
#include <string>

#include "asapp/common/types.h"
#include "geometry/geometry_test_util.h"

namespace asapp::testing {

/// Algebraic identities (idempotence, tangency, orthogonality) hold to this, relative to the norms.
constexpr double kManifoldIdentityTolerance = 1e-12;
/// Y^T Y = I after a retraction, entrywise.
constexpr double kOnManifoldTolerance = 1e-12;
/// How far e(t)/t^2 = ||Retr(x, tv) - (x + tv)|| / t^2 may move between t and t/10, relative, per
/// unit of t (for a unit v the change is O(t)).
constexpr double kSecondOrderRateSlack = 5.0;

/// The operations of one manifold embedded in a space of matrices.
struct ManifoldUnderTest {
  std::string name;                                                 ///< For failure messages.
  std::function<Matrix(std::mt19937&)> random_point;                ///< A random point x.
  std::function<Matrix(const Matrix&, const Matrix&)> project;      ///< Tangent projection P_x(v).
  std::function<Matrix(const Matrix&, const Matrix&)> retract;      ///< Retr_x(v).
  std::function<double(const Matrix&)> manifold_error;              ///< 0 iff x is on the manifold.
  std::function<double(const Matrix&, const Matrix&)> tangent_error;  ///< 0 iff v is tangent at x.
  /// A random tangent vector at x built independently of `project` (so that a projection onto a
  /// smaller subspace cannot hide behind its own test vectors).
  std::function<Matrix(const Matrix&, std::mt19937&)> random_tangent;
};

/// A tangent vector at x of unit Frobenius norm.
inline Matrix RandomUnitTangent(const ManifoldUnderTest& m, const Matrix& x, std::mt19937& rng) {
  Matrix v = m.random_tangent(x, rng);
  return v / v.norm();
}

/// Retr(x, 0) = x.
inline void ExpectRetractionAtZeroIsIdentity(const ManifoldUnderTest& m, const Matrix& x) {
  const Matrix y = m.retract(x, Matrix::Zero(x.rows(), x.cols()));
  EXPECT_LE((y - x).norm(), kManifoldIdentityTolerance * x.norm()) << m.name << ": Retr(x, 0) != x";
}

/// Retr(x, v) is on the manifold for a tangent v of any length.
inline void ExpectRetractionStaysOnManifold(const ManifoldUnderTest& m, const Matrix& x, const Matrix& v) {
  const double err = m.manifold_error(m.retract(x, v));
  EXPECT_LE(err, kOnManifoldTolerance) << m.name << ": Retr(x, v) left the manifold, |v| = " << v.norm();
}

/// ||Retr(x, tv) - (x + tv)|| = O(t^2) for a unit tangent v: the ratio e(t)/t^2 settles to a limit
/// as t shrinks (it would grow like 1/t for a retraction whose derivative at 0 is not the identity).
inline void ExpectFirstOrderAgreement(const ManifoldUnderTest& m, const Matrix& x, const Matrix& v) {
  const std::array<double, 4> steps = {1e-1, 1e-2, 1e-3, 1e-4};
  std::array<double, 4> ratio{};
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const double t = steps[k];
    ratio[k] = (m.retract(x, t * v) - (x + t * v)).norm() / (t * t);
  }
  for (std::size_t k = 0; k + 1 < steps.size(); ++k) {
    EXPECT_LE(std::abs(ratio[k] - ratio[k + 1]), kSecondOrderRateSlack * steps[k] * ratio[k + 1])
        << m.name << ": e(t)/t^2 = " << ratio[k] << " at t = " << steps[k] << " but " << ratio[k + 1]
        << " at t = " << steps[k + 1] << " (not a second-order error)";
  }
  EXPECT_LE(ratio.back(), 10.0) << m.name << ": e(t)/t^2 unexpectedly large for a unit tangent";
}

/// P(P(v)) = P(v).
inline void ExpectProjectionIdempotent(const ManifoldUnderTest& m, const Matrix& x, const Matrix& v) {
  const Matrix pv = m.project(x, v);
  EXPECT_LE((m.project(x, pv) - pv).norm(), kManifoldIdentityTolerance * std::max(1.0, v.norm()))
      << m.name << ": projection is not idempotent";
}

/// P(v) is tangent at x.
inline void ExpectProjectionIsTangent(const ManifoldUnderTest& m, const Matrix& x, const Matrix& v) {
  EXPECT_LE(m.tangent_error(x, m.project(x, v)), kManifoldIdentityTolerance * std::max(1.0, v.norm()))
      << m.name << ": projected vector is not tangent";
}

/// P(w) = w for a tangent w: the projection's range is the whole tangent space.
inline void ExpectProjectionFixesTangentVectors(const ManifoldUnderTest& m, const Matrix& x, const Matrix& w) {
  EXPECT_LE((m.project(x, w) - w).norm(), kManifoldIdentityTolerance * std::max(1.0, w.norm()))
      << m.name << ": projection moves a tangent vector";
}

/// <v - P(v), w> = 0 for every tangent w: the projection is orthogonal.
inline void ExpectProjectionIsOrthogonal(const ManifoldUnderTest& m, const Matrix& x, const Matrix& v,
                                         const Matrix& w) {
  const double inner = Inner(v - m.project(x, v), w);
  EXPECT_LE(std::abs(inner), kManifoldIdentityTolerance * std::max(1.0, v.norm() * w.norm()))
      << m.name << ": residual of the projection is not normal, <v - Pv, w> = " << inner;
}

/// All invariants at one random point with random vectors (one seeded trial).
inline void ExpectManifoldInvariantsHold(const ManifoldUnderTest& m, std::mt19937& rng) {
  const Matrix x = m.random_point(rng);
  ASSERT_LE(m.manifold_error(x), kOnManifoldTolerance) << m.name << ": random point is off the manifold";
  const Matrix ambient = GaussianMatrix(x.rows(), x.cols(), rng);
  const Matrix v = RandomUnitTangent(m, x, rng);
  const Matrix w = RandomUnitTangent(m, x, rng);
  std::uniform_real_distribution<double> log_length(-3.0, 2.0);
  ExpectRetractionAtZeroIsIdentity(m, x);
  ExpectRetractionStaysOnManifold(m, x, std::pow(10.0, log_length(rng)) * v);
  ExpectFirstOrderAgreement(m, x, v);
  ExpectProjectionIdempotent(m, x, ambient);
  ExpectProjectionIsTangent(m, x, ambient);
  ExpectProjectionFixesTangentVectors(m, x, w);
  ExpectProjectionIsOrthogonal(m, x, ambient, w);
}

}  // namespace asapp::testing

#endif  // ASAPP_TESTS_GEOMETRY_MANIFOLD_PROPERTIES_H_
