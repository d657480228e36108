// Finite-difference checks of a cost on the lifted manifold (St(d, r) x R^r)^n: cost against the
// Euclidean gradient (ambient central differences), Riemannian gradient against central differences
// of the cost along the retraction (in every direction of an orthonormal tangent basis, so the whole
// gradient is rebuilt and compared block by block), the Hessian-vector product against central
// differences of the Riemannian gradient along the retraction (projected at X), and the
// second-order expansion f(Retr(X, tV)) = f + t<g, V> + t^2/2 <V, HV> + O(t^3).
// On failure each check names the pose block with the largest error.
#ifndef ASAPP_TESTS_PROBLEM_FD_CHECK_H_
#define ASAPP_TESTS_PROBLEM_FD_CHECK_H_

#include <gtest/gtest.h>

#include <Eigen/QR>
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "asapp/common/types.h"
#include "asapp/geometry/lifted.h"
#include "geometry/geometry_test_util.h"

namespace asapp::testing {

constexpr double kFdStep = 1e-5;              ///< Central-difference step (ambient and along Retr).
constexpr double kFdTolerance = 1e-6;         ///< FD errors, relative to the gradient (or Hessian) scale.
constexpr double kSecondDifferenceStep = 2e-3;  ///< Step of the Richardson-extrapolated second difference.
constexpr double kHessianSymmetryTolerance = 1e-10;  ///< <E_i, H E_j> = <E_j, H E_i>, relative.
constexpr double kTangencyTolerance = 1e-12;  ///< Outputs that must be tangent, relative to their scale.
/// e(t)/t^3 of the second-order model may grow by at most this factor as t shrinks eightfold.
constexpr double kCubicGrowthLimit = 1.5;

/// The functions of one cost on the lifted manifold, all evaluated at an r x (d+1)n point X.
struct DifferentiableProblem {
  std::string name;                                              ///< For failure messages.
  int d = 0;                                                     ///< Pose dimension.
  std::function<double(const Matrix&)> cost;                     ///< f(X).
  std::function<Matrix(const Matrix&)> euclidean_gradient;       ///< Ambient gradient.
  std::function<Matrix(const Matrix&)> riemannian_gradient;      ///< grad f(X).
  std::function<Matrix(const Matrix&, const Matrix&)> hessian;   ///< Hess f(X)[V].
};

/// An orthonormal basis of the tangent space at X; block[k] is the pose that vectors[k] moves.
struct TangentBasis {
  std::vector<Matrix> vectors;
  std::vector<Index> block;
};

/// Per pose k: Y_k Omega (Omega over a skew basis, scaled to unit norm), Y_k^perp e_a e_b^T, and the
/// unit vectors of the p column.
inline TangentBasis MakeTangentBasis(const Matrix& X, int d) {
  TangentBasis basis;
  const Index r = X.rows();
  for (Index k = 0; k < NumLiftedPoses(X, d); ++k) {
    const Index c = k * (d + 1);
    const Matrix Y = X.middleCols(c, d);
    Eigen::HouseholderQR<Matrix> qr(Y);
    const Matrix full = qr.householderQ() * Matrix::Identity(r, r);
    const Matrix Yperp = full.rightCols(r - d);
    auto add = [&](const Matrix& block_value, Index first_col) {
      Matrix E = Matrix::Zero(r, X.cols());
      E.middleCols(first_col, block_value.cols()) = block_value;
      basis.vectors.push_back(E);
      basis.block.push_back(k);
    };
    for (int i = 0; i < d; ++i) {
      for (int j = i + 1; j < d; ++j) {
        Matrix Omega = Matrix::Zero(d, d);
        Omega(i, j) = 1.0 / std::sqrt(2.0);
        Omega(j, i) = -1.0 / std::sqrt(2.0);
        add(Y * Omega, c);
      }
    }
    for (Index a = 0; a < r - d; ++a) {
      for (int b = 0; b < d; ++b) {
        Matrix B = Matrix::Zero(r - d, d);
        B(a, b) = 1.0;
        add(Yperp * B, c);
      }
    }
    for (Index a = 0; a < r; ++a) {
      Matrix u = Matrix::Zero(r, 1);
      u(a, 0) = 1.0;
      add(u, c + d);
    }
  }
  return basis;
}

/// "pose block k (error e of N blocks)" for the block of `diff` with the largest Frobenius norm.
inline std::string WorstBlock(const Matrix& diff, int d) {
  Index worst = 0;
  double worst_norm = -1.0;
  for (Index k = 0; k < NumLiftedPoses(diff, d); ++k) {
    const double e = diff.middleCols(k * (d + 1), d + 1).norm();
    if (e > worst_norm) {
      worst_norm = e;
      worst = k;
    }
  }
  std::ostringstream out;
  out << "worst pose block " << worst << " (error " << worst_norm << ", " << NumLiftedPoses(diff, d)
      << " blocks)";
  return out.str();
}

/// d/dt f(Retr(X, tE)) at t = 0 by central differences.
inline double DirectionalDerivative(const DifferentiableProblem& p, const Matrix& X, const Matrix& E) {
  const double fp = p.cost(LiftedRetraction(X, kFdStep * E, p.d));
  const double fm = p.cost(LiftedRetraction(X, -kFdStep * E, p.d));
  return (fp - fm) / (2.0 * kFdStep);
}

/// The scale that gradient errors are measured against: the larger of the two gradients' norms
/// (near a critical point the Riemannian gradient vanishes while the Euclidean one does not).
inline double GradientScale(const DifferentiableProblem& p, const Matrix& X) {
  return std::max(p.riemannian_gradient(X).norm(), p.euclidean_gradient(X).norm());
}

/// Euclidean gradient against central differences of the cost in every ambient coordinate.
inline void ExpectEuclideanGradientMatchesCost(const DifferentiableProblem& p, const Matrix& X) {
  const Matrix G = p.euclidean_gradient(X);
  ASSERT_EQ(G.rows(), X.rows());
  ASSERT_EQ(G.cols(), X.cols());
  Matrix fd(X.rows(), X.cols());
  for (Index j = 0; j < X.cols(); ++j) {
    for (Index i = 0; i < X.rows(); ++i) {
      Matrix Xp = X, Xm = X;
      Xp(i, j) += kFdStep;
      Xm(i, j) -= kFdStep;
      fd(i, j) = (p.cost(Xp) - p.cost(Xm)) / (2.0 * kFdStep);
    }
  }
  EXPECT_LE((fd - G).norm(), kFdTolerance * GradientScale(p, X))
      << p.name << ": Euclidean gradient disagrees with ambient differences of the cost; "
      << WorstBlock(fd - G, p.d);
}

/// Riemannian gradient: tangent, and equal to sum_k D_k E_k over an orthonormal tangent basis E_k
/// with D_k the derivative of the cost along Retr(X, t E_k); also checked along a random direction.
inline void ExpectRiemannianGradientMatchesCost(const DifferentiableProblem& p, const Matrix& X,
                                                std::mt19937& rng) {
  const Matrix g = p.riemannian_gradient(X);
  const double scale = GradientScale(p, X);
  EXPECT_LE((LiftedTangentProjection(X, g, p.d) - g).norm(), kTangencyTolerance * scale)
      << p.name << ": Riemannian gradient is not tangent; "
      << WorstBlock(LiftedTangentProjection(X, g, p.d) - g, p.d);
  const TangentBasis basis = MakeTangentBasis(X, p.d);
  Matrix rebuilt = Matrix::Zero(X.rows(), X.cols());
  for (const Matrix& E : basis.vectors) rebuilt += DirectionalDerivative(p, X, E) * E;
  EXPECT_LE((rebuilt - g).norm(), kFdTolerance * scale)
      << p.name << ": Riemannian gradient disagrees with differences along the retraction; "
      << WorstBlock(rebuilt - g, p.d);
  Matrix V = RandomLiftedTangent(X, p.d, rng);
  V /= V.norm();
  EXPECT_NEAR(DirectionalDerivative(p, X, V), Inner(g, V), kFdTolerance * scale)
      << p.name << ": d/dt f(Retr(X, tV)) != <grad, V> for a random unit V";
}

/// Hessian: Hess[E_k] against Proj_X of central differences of grad along Retr(X, t E_k), for every
/// basis vector; the outputs tangent; and the matrix <E_i, H E_j> symmetric.
inline void ExpectHessianMatchesGradientDifferences(const DifferentiableProblem& p, const Matrix& X) {
  const TangentBasis basis = MakeTangentBasis(X, p.d);
  const std::size_t m = basis.vectors.size();
  std::vector<Matrix> hv(m), fd(m);
  double scale = 0.0;
  for (std::size_t k = 0; k < m; ++k) {
    const Matrix& E = basis.vectors[k];
    hv[k] = p.hessian(X, E);
    const Matrix gp = p.riemannian_gradient(LiftedRetraction(X, kFdStep * E, p.d));
    const Matrix gm = p.riemannian_gradient(LiftedRetraction(X, -kFdStep * E, p.d));
    fd[k] = LiftedTangentProjection(X, (gp - gm) / (2.0 * kFdStep), p.d);
    scale = std::max(scale, hv[k].norm());
  }
  // Roundoff of the gradient differences is about eps ||G|| / h; keep the floor above it.
  scale += 1e-3 * p.euclidean_gradient(X).norm();
  int reported = 0;
  for (std::size_t k = 0; k < m; ++k) {
    const double err = (hv[k] - fd[k]).norm();
    if (err > kFdTolerance * scale && reported++ < 5) {
      ADD_FAILURE() << p.name << ": Hessian along basis direction " << k << " (pose block " << basis.block[k]
                    << ") disagrees with gradient differences by " << err << " (scale " << scale << "); "
                    << WorstBlock(hv[k] - fd[k], p.d);
    }
    const double tangency = (LiftedTangentProjection(X, hv[k], p.d) - hv[k]).norm();
    EXPECT_LE(tangency, kTangencyTolerance * scale) << p.name << ": Hessian output not tangent, direction " << k;
  }
  double asymmetry = 0.0;
  for (std::size_t i = 0; i < m; ++i)
    for (std::size_t j = i + 1; j < m; ++j)
      asymmetry = std::max(asymmetry,
                           std::abs(Inner(basis.vectors[i], hv[j]) - Inner(basis.vectors[j], hv[i])));
  EXPECT_LE(asymmetry, kHessianSymmetryTolerance * scale) << p.name << ": Hessian is not self-adjoint";
}

/// The second-order model along random unit tangents V: the second derivative of f(Retr(X, tV))
/// equals <V, HV> (polar retraction is second order), and the model error is O(t^3).
inline void ExpectSecondOrderExpansion(const DifferentiableProblem& p, const Matrix& X, std::mt19937& rng) {
  const double f0 = p.cost(X);
  const Matrix g = p.riemannian_gradient(X);
  for (int trial = 0; trial < 3; ++trial) {
    Matrix V = RandomLiftedTangent(X, p.d, rng);
    V /= V.norm();
    const Matrix HV = p.hessian(X, V);
    const double vhv = Inner(V, HV), gv = Inner(g, V);
    auto along = [&](double t) { return p.cost(LiftedRetraction(X, t * V, p.d)); };
    auto second_difference = [&](double t) { return (along(t) + along(-t) - 2.0 * f0) / (t * t); };
    const double h = kSecondDifferenceStep;
    const double curvature = (4.0 * second_difference(h / 2) - second_difference(h)) / 3.0;
    const double scale = HV.norm() + 1e-3 * p.euclidean_gradient(X).norm();
    EXPECT_NEAR(curvature, vhv, kFdTolerance * scale)
        << p.name << ": second derivative of f(Retr(X, tV)) != <V, Hess V>, trial " << trial;
    // Model error e(t) = |f(Retr(X, tV)) - (f + t<g, V> + t^2/2 <V, HV>)|: with the right Hessian
    // e(t)/t^3 settles to a constant as t halves; a Hessian error eps adds eps t^2/2, which makes
    // e(t)/t^3 double at every halving once it dominates.
    const std::array<double, 4> steps = {1e-2, 5e-3, 2.5e-3, 1.25e-3};
    std::array<double, 4> cubic{};
    for (std::size_t k = 0; k < steps.size(); ++k) {
      const double t = steps[k];
      cubic[k] = std::abs(along(t) - (f0 + t * gv + 0.5 * t * t * vhv)) / (t * t * t);
    }
    const double largest_before = std::max({cubic[0], cubic[1], cubic[2]});
    const double roundoff = 1e-14 * std::abs(f0) / std::pow(steps[3], 3);
    EXPECT_LE(cubic[3], kCubicGrowthLimit * largest_before + roundoff)
        << p.name << ": model error not O(t^3): e(t)/t^3 = " << cubic[0] << " " << cubic[1] << " " << cubic[2]
        << " " << cubic[3] << ", trial " << trial;
  }
}

/// All of the above at one point.
inline void ExpectDerivativesMatchFiniteDifferences(const DifferentiableProblem& p, const Matrix& X,
                                                    std::mt19937& rng) {
  ExpectEuclideanGradientMatchesCost(p, X);
  ExpectRiemannianGradientMatchesCost(p, X, rng);
  ExpectHessianMatchesGradientDifferences(p, X);
  ExpectSecondOrderExpansion(p, X, rng);
}

/// Riemannian gradient descent with Armijo backtracking: a point near a critical point, where the
/// Riemannian gradient is small but the Euclidean one is not.
inline Matrix DescendTowardsCriticalPoint(const DifferentiableProblem& p, Matrix X, int iterations) {
  double step = 1.0;
  for (int it = 0; it < iterations; ++it) {
    const Matrix g = p.riemannian_gradient(X);
    const double f = p.cost(X), gg = g.squaredNorm();
    step *= 2.0;
    Matrix next = LiftedRetraction(X, -step * g, p.d);
    while (p.cost(next) > f - 1e-4 * step * gg && step > 1e-12) {
      step /= 2.0;
      next = LiftedRetraction(X, -step * g, p.d);
    }
    X = next;
  }
  return X;
}

}  // namespace asapp::testing

#endif  // ASAPP_TESTS_PROBLEM_FD_CHECK_H_
