// LocalObjective against LocalProblem (gradient, Hessian, preconditioner symmetric positive
// definite on the tangent space), and LocalRtrStepper on a single-robot partition: enough RTR
// iterations reach the certified optimum of the bundled tiny graphs.
#include "asapp/solver/local_objective.h"

#include <gtest/gtest.h>

#include <random>

#include "asapp/geometry/lifted.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/partition.h"
#include "asapp/solver/certifying_solver.h"
#include "asapp/solver/chordal_initialization.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

constexpr int kRank = 5;
constexpr double kAlgebraTolerance = 1e-10;      // relative, the same quantity computed two ways
// ||grad g_a|| after the RTR solve. RTR stops once <g, P g>/2 <= 1e-14 |f| (relative suboptimality),
// which on tiny_2d (|f| 0.48, P^-1 up to ~420) allows ||g|| ~ sqrt(2 * 420 * 1e-14 * 0.48) ~ 2e-6:
// the bound must hold for every iterate the rule may stop at, not for the one rounding happened to give.
constexpr double kLocalGradnormTolerance = 5e-6;
constexpr double kOptimumRelTolerance = 1e-8;     // |lifted cost - f*| / f*
constexpr int kSolveIterations = 100;            // RTR outer iterations for the single-robot solve

double Dot(const Matrix& A, const Matrix& B) { return A.cwiseProduct(B).sum(); }

void ExpectMatrixClose(const Matrix& actual, const Matrix& expected, const std::string& what) {
  ASSERT_EQ(actual.rows(), expected.rows()) << what;
  ASSERT_EQ(actual.cols(), expected.cols()) << what;
  EXPECT_LE((actual - expected).norm(), kAlgebraTolerance * (1.0 + expected.norm())) << what;
}

// Every robot of a 3-robot partition of tiny_2d / tiny_3d (so each one has separators), at a random
// point with random separators.
class LocalObjectiveAgrees : public ::testing::TestWithParam<std::string> {};

TEST_P(LocalObjectiveAgrees, WithLocalProblem) {
  const PoseGraph graph = ReadG2o(testing::DataPath(GetParam()));
  const int d = graph.dim();
  const Partition partition = PartitionContiguous(graph.num_poses(), 3);
  std::mt19937 rng(17);
  for (int a = 0; a < partition.num_robots; ++a) {
    SCOPED_TRACE("robot " + std::to_string(a));
    const LocalProblem problem(MakeRobotView(graph, partition, a));
    ASSERT_GT(problem.num_neighbour_poses(), 0);
    const Matrix X = RandomLiftedPoint(kRank, d, problem.num_own_poses(), rng);
    const Matrix Xhat = RandomLiftedPoint(kRank, d, problem.num_neighbour_poses(), rng);
    LocalObjective objective(problem, Xhat);
    std::string message;
    ASSERT_TRUE(objective.Setup(LocalObjectiveOptions{}, &message)) << message;
    EXPECT_GT(objective.preconditioner_delta(), 0.0);

    Matrix g;
    const double f = objective.Linearize(X, &g);
    EXPECT_NEAR(f, problem.Cost(X, Xhat), kAlgebraTolerance * (1.0 + std::abs(f)));
    EXPECT_NEAR(objective.Cost(X), f, kAlgebraTolerance * (1.0 + std::abs(f)));
    ExpectMatrixClose(g, problem.RiemannianGradient(X, Xhat), "Riemannian gradient");

    const Matrix V = RandomLiftedTangent(X, d, rng), W = RandomLiftedTangent(X, d, rng);
    Matrix HV, HW, PV, PW;
    objective.HessianVectorProduct(V, &HV);
    objective.HessianVectorProduct(W, &HW);
    ExpectMatrixClose(HV, problem.HessianVectorProduct(X, Xhat, V), "Hessian-vector product");
    EXPECT_NEAR(Dot(HV, W), Dot(V, HW), kAlgebraTolerance * HV.norm() * W.norm()) << "Hessian not symmetric";

    objective.Precondition(V, &PV);
    objective.Precondition(W, &PW);
    ExpectMatrixClose(LiftedTangentProjection(X, PV, d), PV, "preconditioned vector not tangent");
    EXPECT_NEAR(Dot(PV, W), Dot(V, PW), kAlgebraTolerance * PV.norm() * W.norm()) << "P not symmetric";
    EXPECT_GT(Dot(PV, V), 0.0) << "P not positive";

    Matrix X_new;
    objective.Retract(0.1 * V, &X_new);
    EXPECT_LE(LiftedStiefelError(X_new, d), kAlgebraTolerance) << "retraction left the manifold";

    // The separators are read by reference: moving them changes the cost.
    Matrix Xhat_moved = Xhat;
    Xhat_moved.col(d).array() += 1.0;
    objective.SetSeparators(Xhat_moved);
    EXPECT_NEAR(objective.Cost(X), problem.Cost(X, Xhat_moved), kAlgebraTolerance * (1.0 + std::abs(f)));
  }
}

INSTANTIATE_TEST_SUITE_P(TinyGraphs, LocalObjectiveAgrees, ::testing::Values("tiny_2d.g2o", "tiny_3d.g2o"));

class LocalRtrSingleRobot : public ::testing::TestWithParam<std::string> {};

TEST_P(LocalRtrSingleRobot, ReachesTheCertifiedOptimum) {
  const PoseGraph graph = ReadG2o(testing::DataPath(GetParam()));
  const int d = graph.dim();
  const CertifySummary certified = SolveCertified(graph, CertifyOptions{});
  ASSERT_TRUE(certified.certified) << certified.BriefReport();

  const Partition partition = PartitionContiguous(graph.num_poses(), 1);
  const LocalProblem problem(MakeRobotView(graph, partition, 0));
  ASSERT_EQ(problem.num_neighbour_poses(), 0);
  std::string message;
  const std::optional<Poses> start = ChordalInitialization(d, graph.num_poses(), graph.measurements(), &message);
  ASSERT_TRUE(start.has_value()) << message;
  std::mt19937 rng(5);
  Matrix X = LiftPoses(*start, RandomLift(kRank, d, rng));
  const Matrix no_separators(kRank, 0);

  LocalRtrStepper stepper;
  LocalRtrOptions options;
  options.iterations = kSolveIterations;
  ASSERT_TRUE(stepper.Initialize(problem, options, &message)) << message;
  const double initial_gradnorm = problem.RiemannianGradient(X, no_separators).norm();
  const LocalStepResult first = stepper.Step(no_separators, &X);
  EXPECT_NEAR(first.gradnorm, initial_gradnorm, kAlgebraTolerance * (1.0 + initial_gradnorm))
      << "gradnorm not reported at the input";
  EXPECT_EQ(first.step, 1.0);
  EXPECT_GT(first.direction_norm, 0.0);
  ::testing::Test::RecordProperty("rtr", stepper.last_summary().BriefReport());

  const double gradnorm = problem.RiemannianGradient(X, no_separators).norm();
  EXPECT_LT(gradnorm, kLocalGradnormTolerance) << stepper.last_summary().FullReport();
  const LocalStepResult second = stepper.Step(no_separators, &X);
  EXPECT_NEAR(second.gradnorm, gradnorm, kAlgebraTolerance * (1.0 + gradnorm));
  EXPECT_LE(LiftedStiefelError(X, d), kAlgebraTolerance);
  // One robot: the local cost is the whole lifted cost tr(X Q X^T).
  testing::ExpectRelativeClose(problem.Cost(X, no_separators), certified.f_star, kOptimumRelTolerance,
                               "lifted cost vs certified f*");
}

INSTANTIATE_TEST_SUITE_P(TinyGraphs, LocalRtrSingleRobot, ::testing::Values("tiny_2d.g2o", "tiny_3d.g2o"));

TEST(LocalRtrStepper, RejectsInvalidOptions) {
  const PoseGraph graph = ReadG2o(testing::DataPath("tiny_2d.g2o"));
  const LocalProblem problem(MakeRobotView(graph, PartitionContiguous(graph.num_poses(), 1), 0));
  LocalRtrStepper stepper;
  LocalRtrOptions options;
  options.iterations = 0;
  std::string message;
  EXPECT_FALSE(stepper.Initialize(problem, options, &message));
  EXPECT_NE(message.find("iterations"), std::string::npos) << message;
}

}  // namespace
}  // namespace asapp
