// Evaluation of SE(d) estimates (evaluation.h): MleGradientNorm is the norm of the Riemannian
// gradient of the MLE cost on (SO(d) x R^d)^n, rebuilt here by central differences of MleCost along
// the retraction in every direction of an orthonormal tangent basis; an estimate that agrees with
// noise-free measurements has zero cost and zero gradient.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "asapp/geometry/lifted.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/problem/evaluation.h"
#include "asapp/problem/lifted_problem.h"
#include "problem/fd_check.h"
#include "problem/random_graph.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

using testing::SeedLabel;

constexpr double kFdRelativeTolerance = 1e-6;  // gradient norm vs its finite-difference rebuild
constexpr double kZeroTolerance = 1e-12;       // relative to ||Q|| ||X||^2 (cost) or ||Q|| ||X|| (gradient)
constexpr double kTolerance = 1e-12;
constexpr int kSeeds = 5;

// The FD rebuild of the Riemannian gradient of MleCost at `poses` (r = d): sum_k D_k E_k over an
// orthonormal basis E_k of the tangent space of (SO(d) x R^d)^n, D_k = d/dt MleCost(Retr(X, t E_k)).
Matrix FiniteDifferenceGradient(const PoseGraph& graph, const Poses& poses) {
  const int d = graph.dim();
  testing::DifferentiableProblem p;
  p.d = d;
  p.cost = [&graph, d](const Matrix& X) { return MleCost(graph, MatrixToPoses(X, d)); };
  const Matrix X = PosesToMatrix(poses);
  Matrix g = Matrix::Zero(X.rows(), X.cols());
  for (const Matrix& E : testing::MakeTangentBasis(X, d).vectors) g += testing::DirectionalDerivative(p, X, E) * E;
  return g;
}

void ExpectGradientNormMatchesFiniteDifferences(const PoseGraph& graph, const Poses& poses) {
  const double gradnorm = MleGradientNorm(graph, poses);
  const Matrix fd = FiniteDifferenceGradient(graph, poses);
  const Matrix G = LiftedProblem(graph).EuclideanGradient(PosesToMatrix(poses));
  EXPECT_NEAR(gradnorm, fd.norm(), kFdRelativeTolerance * std::max(gradnorm, G.norm()));
  // The vector itself, not only its norm, is the lifted Riemannian gradient at r = d.
  const Matrix grad = LiftedProblem(graph).RiemannianGradient(PosesToMatrix(poses));
  EXPECT_LE((grad - fd).norm(), kFdRelativeTolerance * std::max(gradnorm, G.norm()))
      << testing::WorstBlock(grad - fd, graph.dim());
}

TEST(MleGradientNorm, IsTheNormOfTheRiemannianGradientOnRandomGraphs) {
  for (int d : {2, 3}) {
    for (int s = 0; s < kSeeds; ++s) {
      const unsigned seed = 10u + static_cast<unsigned>(s);
      SCOPED_TRACE(SeedLabel(seed) + ", d = " + std::to_string(d));
      std::mt19937 rng(seed);
      const std::size_t n = 9;
      const PoseGraph graph = testing::MakeGraph(d, n, testing::RandomMeasurements(d, n, 6, rng));
      ExpectGradientNormMatchesFiniteDifferences(graph, testing::RandomPoses(d, n, rng, 2.0));
    }
  }
}

TEST(MleGradientNorm, IsTheNormOfTheRiemannianGradientOnDataGraphs) {
  for (const char* name : {"tiny_2d.g2o", "tiny_3d.g2o"}) {
    SCOPED_TRACE(name);
    const PoseGraph graph = ReadG2o(testing::DataPath(name));
    ASSERT_TRUE(graph.has_initial_estimate());
    ExpectGradientNormMatchesFiniteDifferences(graph, graph.initial_estimate());
  }
}

TEST(MleGradientNorm, IsInvariantUnderGlobalRigidMotion) {
  for (int d : {2, 3}) {
    const unsigned seed = 20u + static_cast<unsigned>(d);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    const std::size_t n = 8;
    const PoseGraph graph = testing::MakeGraph(d, n, testing::RandomMeasurements(d, n, 5, rng));
    const Poses poses = testing::RandomPoses(d, n, rng, 2.0);
    // A left rigid motion rotates every residual and gradient block by R_G: the norm is unchanged.
    const Pose G = testing::RandomPose(d, rng, 3.0);
    Poses moved;
    for (const Pose& p : poses) moved.push_back(G * p);
    const double gradnorm = MleGradientNorm(graph, poses);
    EXPECT_NEAR(MleGradientNorm(graph, moved), gradnorm, 1e-10 * gradnorm);
  }
}

// Poses, measurements made exactly from them: every residual vanishes, so cost and gradient are zero
// up to rounding, also after moving the whole estimate rigidly (the gauge).
TEST(MleGradientNorm, IsZeroForAnEstimateThatAgreesWithNoiseFreeMeasurements) {
  for (int d : {2, 3}) {
    for (int s = 0; s < kSeeds; ++s) {
      const unsigned seed = 30u + static_cast<unsigned>(s);
      SCOPED_TRACE(SeedLabel(seed) + ", d = " + std::to_string(d));
      std::mt19937 rng(seed);
      const std::size_t n = 12;
      const Poses truth = testing::RandomPoses(d, n, rng, 5.0);
      const PoseGraph graph =
          testing::MakeGraph(d, n, testing::NoiseFreeMeasurements(truth, testing::RandomEdges(n, 10, rng), rng));
      const Pose G = testing::RandomPose(d, rng, 3.0);
      Poses moved;
      for (const Pose& p : truth) moved.push_back(G * p);
      const double q_norm = Matrix(LiftedProblem(graph).Q()).norm();
      for (const Poses* poses : {&truth, static_cast<const Poses*>(&moved)}) {
        const double x_norm = PosesToMatrix(*poses).norm();
        EXPECT_LE(std::abs(MleCost(graph, *poses)), kZeroTolerance * q_norm * x_norm * x_norm);
        EXPECT_LE(MleGradientNorm(graph, *poses), kZeroTolerance * q_norm * x_norm);
        const EstimateEvaluation e = EvaluateEstimate(graph, *poses, &truth);
        ASSERT_TRUE(e.errors.has_value());
        EXPECT_LE(e.errors->rotation_rmse_deg, 1e-6);
        EXPECT_LE(e.errors->translation_rmse_m, 1e-9);
      }
      // Any perturbation of one pose makes both positive.
      Poses off = truth;
      off[3].t(0) += 0.1;
      EXPECT_GT(MleCost(graph, off), 1e-6);
      EXPECT_GT(MleGradientNorm(graph, off), 1e-6);
    }
  }
}

TEST(EvaluateEstimate, AgreesWithTheSeparateMetrics) {
  std::mt19937 rng(40);
  SCOPED_TRACE(SeedLabel(40));
  for (int d : {2, 3}) {
    const std::size_t n = 10;
    const PoseGraph graph = testing::MakeGraph(d, n, testing::RandomMeasurements(d, n, 4, rng));
    const Poses poses = testing::RandomPoses(d, n, rng);
    const EstimateEvaluation e = EvaluateEstimate(graph, poses);
    EXPECT_NEAR(e.cost, MleCost(graph, poses), kTolerance * e.cost);
    EXPECT_NEAR(e.gradnorm, MleGradientNorm(graph, poses), kTolerance * e.gradnorm);
    EXPECT_FALSE(e.errors.has_value()) << "errors without a reference";
    const Poses reference = testing::RandomPoses(d, n, rng);
    const EstimateEvaluation with_ref = EvaluateEstimate(graph, poses, &reference);
    ASSERT_TRUE(with_ref.errors.has_value());
    const TrajectoryErrors direct = ComputeTrajectoryErrors(poses, reference);
    EXPECT_NEAR(with_ref.errors->rotation_rmse_deg, direct.rotation_rmse_deg, kTolerance);
    EXPECT_NEAR(with_ref.errors->translation_rmse_m, direct.translation_rmse_m, kTolerance);
  }
}

}  // namespace
}  // namespace asapp
