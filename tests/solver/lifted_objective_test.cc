// LiftedObjective: cost, gradient and Hessian against LiftedProblem and finite differences along the
// retraction; the preconditioners are symmetric positive definite on the tangent space; the
// tangent-coordinate Hessian inverts the Hessian.
#include "asapp/solver/lifted_objective.h"

#include <gtest/gtest.h>

#include <random>

#include "asapp/geometry/lifted.h"
#include "asapp/problem/lifted_problem.h"
#include "asapp/solver/certifying_solver.h"
#include "solver/solver_test_graphs.h"

namespace asapp {
namespace {

constexpr double kAlgebraTolerance = 1e-9;   // relative, identities computed two ways
constexpr double kFiniteDifferenceTolerance = 1e-6;  // relative to the gradient / Hessian scale
constexpr double kFiniteDifferenceStep = 1e-5;
constexpr double kCurvatureStep = 1e-3;       // second differences: larger step, O(h^2) error
constexpr double kCurvatureTolerance = 1e-4;  // relative to ||Hess V|| ||V||
constexpr double kInverseTolerance = 1e-5;   // ||H P W - W|| / ||W|| with the tiny tangent shift

Measurements SurveyMeasurements() { return testing::NoisySurvey2D(24, 6, 11).measurements(); }

// A random lifted point whose translations sit far from the origin (as in real maps).
Matrix FarPoint(int r, int d, Index n, std::mt19937& rng) {
  Matrix X = RandomLiftedPoint(r, d, n, rng);
  for (Index k = 0; k < n; ++k) X.col(k * (d + 1) + d).array() += 300.0;
  return X;
}

double Dot(const Matrix& A, const Matrix& B) { return A.cwiseProduct(B).sum(); }

// 8 poses on a helix, each measured to its next two (noisy).
Measurements Helix3D(std::mt19937& rng) {
  Poses truth(8);
  for (std::size_t k = 0; k < truth.size(); ++k) {
    truth[k] = Pose{Eigen::AngleAxisd(0.3 * static_cast<double>(k), Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                    Vector::Constant(3, static_cast<double>(k))};
  }
  Measurements ms;
  for (std::size_t k = 0; k < truth.size(); ++k)
    for (std::size_t j = k + 1; j < std::min(truth.size(), k + 3); ++j)
      ms.push_back(testing::NoisyMeasurement(truth[k], truth[j], k, j, 0.1, 0.1, 3.0, 2.0, rng));
  return ms;
}

TEST(LiftedObjective, CostGradientAndHessianMatchLiftedProblem) {
  for (int r : {2, 3, 5}) {
    std::mt19937 rng(100 + r);
    SCOPED_TRACE("rank " + std::to_string(r) + ", seed " + std::to_string(100 + r));
    const Measurements ms = SurveyMeasurements();
    LiftedObjective objective(2, 24, ms);
    ASSERT_TRUE(objective.Setup());
    const LiftedProblem problem(2, 24, ms);
    const Matrix X = FarPoint(r, 2, 24, rng);
    Matrix gradient;
    const double f = objective.Linearize(X, &gradient);
    EXPECT_NEAR(f, problem.Cost(X), kAlgebraTolerance * std::abs(problem.Cost(X)));
    EXPECT_NEAR(objective.Cost(X), f, kAlgebraTolerance * std::abs(f));
    const Matrix expected = problem.RiemannianGradient(X);
    EXPECT_LE((gradient - expected).norm(), 1e-7 * expected.norm());
    const Matrix V = RandomLiftedTangent(X, 2, rng);
    Matrix HV;
    objective.HessianVectorProduct(V, &HV);
    const Matrix expected_HV = problem.HessianVectorProduct(X, V);
    EXPECT_LE((HV - expected_HV).norm(), 1e-7 * expected_HV.norm());
  }
}

TEST(LiftedObjective, DerivativesMatchFiniteDifferencesAlongTheRetraction) {
  for (int d : {2, 3}) {
    for (unsigned seed : {1u, 2u, 3u}) {
      std::mt19937 rng(seed);
      SCOPED_TRACE("d " + std::to_string(d) + ", seed " + std::to_string(seed));
      const Measurements use = d == 2 ? SurveyMeasurements() : Helix3D(rng);
      const Index n = d == 2 ? 24 : 8;
      LiftedObjective objective(d, static_cast<std::size_t>(n), use);
      ASSERT_TRUE(objective.Setup());
      const Matrix X = RandomLiftedPoint(d + 2, d, n, rng);
      Matrix gradient;
      const double f = objective.Linearize(X, &gradient);
      const Matrix V = RandomLiftedTangent(X, d, rng);
      Matrix plus, minus;
      objective.Retract(kFiniteDifferenceStep * V, &plus);
      objective.Retract(-kFiniteDifferenceStep * V, &minus);
      const double f_plus = objective.Cost(plus), f_minus = objective.Cost(minus);
      const double directional = (f_plus - f_minus) / (2.0 * kFiniteDifferenceStep);
      EXPECT_NEAR(directional, Dot(gradient, V), kFiniteDifferenceTolerance * gradient.norm() * V.norm());
      // The polar retraction is second order, so the second difference is <V, Hess V>.
      Matrix HV, plus2, minus2;
      objective.HessianVectorProduct(V, &HV);
      objective.Retract(kCurvatureStep * V, &plus2);
      objective.Retract(-kCurvatureStep * V, &minus2);
      const double curvature =
          (objective.Cost(plus2) - 2.0 * f + objective.Cost(minus2)) / (kCurvatureStep * kCurvatureStep);
      EXPECT_NEAR(curvature, Dot(V, HV), kCurvatureTolerance * HV.norm() * V.norm());
    }
  }
}

TEST(LiftedObjective, PreconditionersAreSymmetricPositiveDefiniteOnTheTangentSpace) {
  for (LiftedPreconditioner kind : {LiftedPreconditioner::kDataMatrix, LiftedPreconditioner::kTangentHessian}) {
    SCOPED_TRACE(PreconditionerName(kind));
    std::mt19937 rng(7);
    const Measurements ms = SurveyMeasurements();
    LiftedObjectiveOptions options;
    options.preconditioner = kind;
    LiftedObjective objective(2, 24, ms, options);
    ASSERT_TRUE(objective.Setup());
    // The certified optimum: there the tangent Hessian is positive semidefinite, so it is used.
    const CertifySummary s = SolveCertified(2, 24, ms, CertifyOptions{});
    ASSERT_TRUE(s.certified);
    Matrix gradient;
    objective.Linearize(s.X, &gradient);
    EXPECT_EQ(objective.using_tangent_hessian(), kind == LiftedPreconditioner::kTangentHessian);
    const Matrix U = RandomLiftedTangent(s.X, 2, rng), V = RandomLiftedTangent(s.X, 2, rng);
    Matrix PU, PV;
    objective.Precondition(U, &PU);
    objective.Precondition(V, &PV);
    EXPECT_NEAR(Dot(U, PV), Dot(PU, V), kAlgebraTolerance * PU.norm() * V.norm());
    EXPECT_GT(Dot(V, PV), 0.0);
    EXPECT_LE((LiftedTangentProjection(s.X, PV, 2) - PV).norm(), kAlgebraTolerance * PV.norm());
  }
}

TEST(LiftedObjective, TangentHessianPreconditionerInvertsTheHessian) {
  std::mt19937 rng(5);
  const Measurements ms = SurveyMeasurements();
  LiftedObjectiveOptions options;
  options.preconditioner = LiftedPreconditioner::kTangentHessian;
  LiftedObjective objective(2, 24, ms, options);
  ASSERT_TRUE(objective.Setup());
  const CertifySummary s = SolveCertified(2, 24, ms, CertifyOptions{});
  ASSERT_TRUE(s.certified);
  Matrix gradient;
  objective.Linearize(s.X, &gradient);
  ASSERT_TRUE(objective.using_tangent_hessian());
  // W in the range of the Hessian (no gauge component): H P W = W up to the tiny shift.
  Matrix W, PW, HPW;
  objective.HessianVectorProduct(RandomLiftedTangent(s.X, 2, rng), &W);
  objective.Precondition(W, &PW);
  objective.HessianVectorProduct(PW, &HPW);
  EXPECT_LE((HPW - W).norm(), kInverseTolerance * W.norm());
}

TEST(LiftedObjective, RetractionStaysOnTheManifold) {
  for (int d : {2, 3}) {
    for (int r : {d, d + 2}) {
      std::mt19937 rng(static_cast<unsigned>(10 * d + r));
      SCOPED_TRACE("d " + std::to_string(d) + ", r " + std::to_string(r));
      std::mt19937 graph_rng(4);
      LiftedObjective objective(d, d == 2 ? 24 : 8, d == 2 ? SurveyMeasurements() : Helix3D(graph_rng));
      ASSERT_TRUE(objective.Setup());
      const Matrix X = RandomLiftedPoint(r, d, d == 2 ? 24 : 8, rng);
      Matrix gradient, X_new;
      objective.Linearize(X, &gradient);
      for (double scale : {1e-6, 1e-3, 1.0, 3.0}) {
        const Matrix V = RandomLiftedTangent(X, d, rng);
        objective.Retract(scale * V, &X_new);
        EXPECT_LE(LiftedStiefelError(X_new, d), 1e-13) << "scale " << scale;
        EXPECT_LE((X_new - LiftedRetraction(X, scale * V, d)).norm(), 1e-12 * (1.0 + scale)) << "scale " << scale;
      }
      objective.Retract(Matrix::Zero(X.rows(), X.cols()), &X_new);
      EXPECT_LE((X_new - X).norm(), 1e-13 * X.norm());
    }
  }
}

TEST(LiftedObjectiveOptions, RejectsNonPositiveShifts) {
  LiftedObjectiveOptions options;
  std::string error;
  EXPECT_TRUE(options.IsValid(&error));
  options.preconditioner_shift = 0.0;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("preconditioner_shift"), std::string::npos);
  options = LiftedObjectiveOptions{};
  options.tangent_shift = -1.0;
  EXPECT_FALSE(options.IsValid(&error));
}

}  // namespace
}  // namespace asapp
