// Finite-difference checks of LiftedProblem and LocalProblem (fd_check.h): cost vs Euclidean
// gradient, Riemannian gradient vs differences along the retraction, Hessian-vector products vs
// gradient differences and the second-order expansion. Random graphs built in the test, and the
// repository's data/tiny_2d.g2o and data/tiny_3d.g2o; random points, lifted VERTEX estimates, and
// points near a critical point.
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "asapp/geometry/lifted.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/partition.h"
#include "asapp/problem/lifted_problem.h"
#include "asapp/problem/local_problem.h"
#include "problem/fd_check.h"
#include "problem/random_graph.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

using testing::DifferentiableProblem;
using testing::SeedLabel;

constexpr double kTolerance = 1e-12;  // wrappers that must agree with the lifted.h functions
constexpr int kSeeds = 4;
constexpr std::size_t kRandomPoses = 7;
constexpr std::size_t kRandomLoops = 5;
constexpr int kDescentIterations = 300;
// After the descent the Riemannian gradient must be this much smaller than the Euclidean one, so
// that the check really runs in the near-critical regime.
constexpr double kNearCriticalRatio = 1e-2;

struct Shape {
  int d;
  int r;
};

std::string ShapeName(const ::testing::TestParamInfo<Shape>& info) {
  return "d" + std::to_string(info.param.d) + "r" + std::to_string(info.param.r);
}

DifferentiableProblem Wrap(const LiftedProblem& problem, const std::string& name) {
  DifferentiableProblem p;
  p.name = name;
  p.d = problem.dim();
  p.cost = [&problem](const Matrix& X) { return problem.Cost(X); };
  p.euclidean_gradient = [&problem](const Matrix& X) { return problem.EuclideanGradient(X); };
  p.riemannian_gradient = [&problem](const Matrix& X) { return problem.RiemannianGradient(X); };
  p.hessian = [&problem](const Matrix& X, const Matrix& V) { return problem.HessianVectorProduct(X, V); };
  return p;
}

// Robot a's local problem as a function of X_a alone, with the separators Xhat held fixed.
DifferentiableProblem Wrap(const LocalProblem& problem, const Matrix& Xhat, const std::string& name) {
  DifferentiableProblem p;
  p.name = name;
  p.d = problem.dim();
  p.cost = [&problem, Xhat](const Matrix& X) { return problem.Cost(X, Xhat); };
  p.euclidean_gradient = [&problem, Xhat](const Matrix& X) { return problem.EuclideanGradient(X, Xhat); };
  p.riemannian_gradient = [&problem, Xhat](const Matrix& X) { return problem.RiemannianGradient(X, Xhat); };
  p.hessian = [&problem, Xhat](const Matrix& X, const Matrix& V) {
    return problem.HessianVectorProduct(X, Xhat, V);
  };
  return p;
}

std::string DataFile(int d) { return testing::DataPath(d == 2 ? "tiny_2d.g2o" : "tiny_3d.g2o"); }

class LiftedProblemDerivatives : public ::testing::TestWithParam<Shape> {};

TEST_P(LiftedProblemDerivatives, MatchFiniteDifferencesOnRandomGraphs) {
  const auto [d, r] = GetParam();
  for (int s = 0; s < kSeeds; ++s) {
    const unsigned seed = 10u + static_cast<unsigned>(s);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    const LiftedProblem problem(d, kRandomPoses, testing::RandomMeasurements(d, kRandomPoses, kRandomLoops, rng));
    const Matrix X = RandomLiftedPoint(r, d, static_cast<Index>(kRandomPoses), rng);
    testing::ExpectDerivativesMatchFiniteDifferences(Wrap(problem, "random graph"), X, rng);
  }
}

// The file's VERTEX estimate lifted with a random Stiefel lift, and a random lifted point.
TEST_P(LiftedProblemDerivatives, MatchFiniteDifferencesOnDataGraphs) {
  const auto [d, r] = GetParam();
  const PoseGraph graph = ReadG2o(DataFile(d));
  ASSERT_TRUE(graph.has_initial_estimate());
  const LiftedProblem problem(graph);
  for (int s = 0; s < kSeeds; ++s) {
    const unsigned seed = 20u + static_cast<unsigned>(s);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    const Matrix lifted = LiftPoses(graph.initial_estimate(), RandomLift(r, d, rng));
    testing::ExpectDerivativesMatchFiniteDifferences(Wrap(problem, "lifted VERTEX estimate"), lifted, rng);
    const Matrix X = RandomLiftedPoint(r, d, problem.num_poses(), rng);
    testing::ExpectDerivativesMatchFiniteDifferences(Wrap(problem, "random point"), X, rng);
  }
}

// Near a critical point the Riemannian gradient is small and the tolerances follow the Euclidean
// gradient; the Hessian's curvature term sym(Y^T G) is large there relative to grad.
TEST_P(LiftedProblemDerivatives, MatchFiniteDifferencesNearACriticalPoint) {
  const auto [d, r] = GetParam();
  const PoseGraph graph = ReadG2o(DataFile(d));
  const LiftedProblem problem(graph);
  const DifferentiableProblem p = Wrap(problem, "near-critical point");
  for (int s = 0; s < 2; ++s) {
    const unsigned seed = 30u + static_cast<unsigned>(s);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    const Matrix start = LiftPoses(graph.initial_estimate(), RandomLift(r, d, rng));
    const Matrix X = testing::DescendTowardsCriticalPoint(p, start, kDescentIterations);
    ASSERT_LE(problem.RiemannianGradient(X).norm(), kNearCriticalRatio * problem.EuclideanGradient(X).norm())
        << "descent did not reach the near-critical regime";
    testing::ExpectDerivativesMatchFiniteDifferences(p, X, rng);
  }
}

INSTANTIATE_TEST_SUITE_P(AllShapes, LiftedProblemDerivatives,
                         ::testing::Values(Shape{2, 2}, Shape{2, 5}, Shape{3, 3}, Shape{3, 5}), ShapeName);

TEST(LiftedProblem, WrappersAgreeWithTheLiftedManifoldFunctions) {
  std::mt19937 rng(40);
  SCOPED_TRACE(SeedLabel(40));
  for (int d : {2, 3}) {
    const LiftedProblem problem(d, kRandomPoses, testing::RandomMeasurements(d, kRandomPoses, kRandomLoops, rng));
    EXPECT_EQ(problem.dim(), d);
    EXPECT_EQ(problem.num_poses(), static_cast<Index>(kRandomPoses));
    EXPECT_EQ(problem.Q().rows(), static_cast<Index>((d + 1) * kRandomPoses));
    const Matrix X = RandomLiftedPoint(5, d, static_cast<Index>(kRandomPoses), rng);
    const Matrix V = testing::GaussianMatrix(X.rows(), X.cols(), rng);
    const Matrix G = problem.EuclideanGradient(X);
    EXPECT_LE((problem.RiemannianGradient(X, G) - problem.RiemannianGradient(X)).norm(), kTolerance * G.norm());
    EXPECT_LE((problem.ProjectTangent(X, V) - LiftedTangentProjection(X, V, d)).norm(), kTolerance);
    const Matrix W = LiftedTangentProjection(X, V, d);
    EXPECT_LE((problem.Retract(X, W) - LiftedRetraction(X, W, d)).norm(), kTolerance);
    // 2 X Q, written out with the dense Q.
    EXPECT_LE((G - 2.0 * X * Matrix(problem.Q())).norm(), kTolerance * G.norm());
  }
}

// LocalProblem of every robot: random X_a and random neighbour separators held fixed.
class LocalProblemDerivatives : public ::testing::TestWithParam<Shape> {};

TEST_P(LocalProblemDerivatives, MatchFiniteDifferencesOnRandomGraphs) {
  const auto [d, r] = GetParam();
  for (int s = 0; s < kSeeds; ++s) {
    const unsigned seed = 50u + static_cast<unsigned>(s);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    const std::size_t n = 12;
    const PoseGraph graph = testing::MakeGraph(d, n, testing::RandomMeasurements(d, n, 8, rng));
    const Partition partition = PartitionContiguous(n, 3);
    for (int a = 0; a < partition.num_robots; ++a) {
      SCOPED_TRACE("robot " + std::to_string(a));
      const LocalProblem local(MakeRobotView(graph, partition, a));
      const Matrix Xhat = RandomLiftedPoint(r, d, local.num_neighbour_poses(), rng);
      const Matrix Xa = RandomLiftedPoint(r, d, local.num_own_poses(), rng);
      testing::ExpectDerivativesMatchFiniteDifferences(Wrap(local, Xhat, "local problem"), Xa, rng);
    }
  }
}

TEST_P(LocalProblemDerivatives, MatchFiniteDifferencesOnDataGraphs) {
  const auto [d, r] = GetParam();
  const PoseGraph graph = ReadG2o(DataFile(d));
  for (int robots : {2, 3}) {
    const Partition partition = PartitionContiguous(graph.num_poses(), robots);
    const unsigned seed = 60u + static_cast<unsigned>(robots);
    SCOPED_TRACE(SeedLabel(seed) + ", " + std::to_string(robots) + " robots");
    std::mt19937 rng(seed);
    const Matrix lift = RandomLift(r, d, rng);
    const Matrix X = LiftPoses(graph.initial_estimate(), lift);
    for (int a = 0; a < robots; ++a) {
      SCOPED_TRACE("robot " + std::to_string(a));
      const LocalProblem local(MakeRobotView(graph, partition, a));
      ASSERT_GT(local.num_neighbour_poses(), 0) << "the data graph should have inter-robot edges";
      // Separators from the lifted estimate (fresh) and from a random point (stale, unrelated).
      const Matrix fresh = local.ExtractNeighbours(X);
      const Matrix stale = RandomLiftedPoint(r, d, local.num_neighbour_poses(), rng);
      testing::ExpectDerivativesMatchFiniteDifferences(Wrap(local, fresh, "fresh separators"),
                                                       local.ExtractOwn(X), rng);
      testing::ExpectDerivativesMatchFiniteDifferences(Wrap(local, stale, "stale separators"),
                                                       local.ExtractOwn(X), rng);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllShapes, LocalProblemDerivatives,
                         ::testing::Values(Shape{2, 2}, Shape{2, 5}, Shape{3, 3}, Shape{3, 5}), ShapeName);

}  // namespace
}  // namespace asapp
