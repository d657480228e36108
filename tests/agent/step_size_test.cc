// The step-size rule of Theorem 1 (eq. (14)/(15)) and the constants asapp feeds into it: the
// Gershgorin bound on lambda_max(Q), the delay bound B, and alpha = 1 for the polar retraction.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>

#include "asapp/agent/step_size.h"
#include "asapp/geometry/lifted.h"
#include "asapp/geometry/stiefel.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/partition.h"
#include "asapp/problem/lifted_problem.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

constexpr double kAlgebraTolerance = 1e-12;
constexpr double kEigenTolerance = 1e-9;  // relative slack of the dense eigenvalue
constexpr double kRetractionSlack = 1e-12;
constexpr double kMaxPoissonTail = 5e-3;  // B is meant to be about the 99.9% quantile
constexpr int kRetractionTrials = 2000;

StepSizeInputs Inputs(double L, double rho, double B, double alpha = 1.0) {
  StepSizeInputs in;
  in.L = L;
  in.rho = rho;
  in.B = B;
  in.alpha = alpha;
  return in;
}

/// Left side of eq. (14): 2 rho alpha^2 B^2 L^2 g^2 + L g - 1.
double Eq14(const StepSizeInputs& in, double g) {
  return 2.0 * in.rho * in.alpha * in.alpha * in.B * in.B * in.L * in.L * g * g + in.L * g - 1.0;
}

TEST(TheoremOneStep, IsOneOverLWithoutDelay) {
  for (double L : {0.5, 1.0, 2.0, 37.5, 1e4}) {
    SCOPED_TRACE("L = " + std::to_string(L));
    EXPECT_NEAR(TheoremOneStep(Inputs(L, 0.4, 0.0)), 1.0 / L, kAlgebraTolerance / L);
  }
}

TEST(TheoremOneStep, SolvesEquationFourteenWithEquality) {
  for (double L : {0.5, 2.0, 80.0})
    for (double rho : {0.2, 0.5, 1.0})
      for (double B : {0.5, 1.0, 3.0, 25.0, 1000.0})
        for (double alpha : {1.0, 1.5}) {
          SCOPED_TRACE("L " + std::to_string(L) + " rho " + std::to_string(rho) + " B " + std::to_string(B) +
                       " alpha " + std::to_string(alpha));
          const StepSizeInputs in = Inputs(L, rho, B, alpha);
          const double g = TheoremOneStep(in);
          EXPECT_GT(g, 0.0);
          EXPECT_LT(g, 1.0 / L) << "a delay must shrink the step";
          EXPECT_NEAR(Eq14(in, g), 0.0, kAlgebraTolerance);
          // Any larger step violates (14): gamma_bar is the largest admissible step.
          EXPECT_GT(Eq14(in, g * (1.0 + 1e-6)), 0.0);
        }
}

TEST(TheoremOneStep, DecreasesWithDelayAndDensity) {
  double previous = TheoremOneStep(Inputs(2.0, 0.5, 0.0));
  for (double B : {0.01, 0.1, 1.0, 2.0, 10.0, 100.0, 1e4}) {
    const double g = TheoremOneStep(Inputs(2.0, 0.5, B));
    EXPECT_LT(g, previous) << "B = " << B;
    previous = g;
  }
  previous = std::numeric_limits<double>::infinity();
  for (double rho : {0.05, 0.1, 0.3, 0.6, 1.0}) {
    const double g = TheoremOneStep(Inputs(2.0, rho, 10.0));
    EXPECT_LT(g, previous) << "rho = " << rho;
    previous = g;
  }
  // Continuity at B = 0: a tiny delay gives nearly 1/L.
  EXPECT_NEAR(TheoremOneStep(Inputs(2.0, 0.5, 1e-6)), 0.5, 1e-9);
}

struct GraphCase {
  std::string file;
  int robots;  // 0: by symbol keys
};

class GershgorinTest : public ::testing::TestWithParam<GraphCase> {};

TEST_P(GershgorinTest, MaxOverRobotsBoundsTheLargestEigenvalueOfQ) {
  const GraphCase c = GetParam();
  SCOPED_TRACE(c.file + " robots " + std::to_string(c.robots));
  const PoseGraph graph = ReadG2o(testing::DataPath(c.file));
  const Partition partition = PartitionGraph(graph, c.robots);
  double bound = 0.0;
  for (int a = 0; a < partition.num_robots; ++a)
    bound = std::max(bound, LocalGershgorinBound(MakeRobotView(graph, partition, a)));
  const Matrix Q = Matrix(LiftedProblem(graph).Q());
  const Eigen::SelfAdjointEigenSolver<Matrix> eig(Q, Eigen::EigenvaluesOnly);
  const double lambda_max = eig.eigenvalues().maxCoeff();
  EXPECT_GE(bound, lambda_max * (1.0 - kEigenTolerance));
  // Each row of Q belongs to exactly one robot, so the team maximum is the global Gershgorin bound.
  const double global = Q.cwiseAbs().rowwise().sum().maxCoeff();
  EXPECT_NEAR(bound, global, kEigenTolerance * global);
}

INSTANTIATE_TEST_SUITE_P(BundledGraphs, GershgorinTest,
                         ::testing::Values(GraphCase{"tiny_2d.g2o", 1}, GraphCase{"tiny_2d.g2o", 3},
                                           GraphCase{"tiny_2d.g2o", 12}, GraphCase{"tiny_3d.g2o", 2},
                                           GraphCase{"tiny_3d.g2o", 5}, GraphCase{"sim3_small/graph.g2o", 0}));

TEST(RobotGraphSparsity, IsMaxDegreeOverTeamSize) {
  const PoseGraph graph = ReadG2o(testing::DataPath("sim3_small/graph.g2o"));
  const Partition partition = PartitionGraph(graph, 0);
  std::vector<RobotView> views;
  std::size_t max_degree = 0;
  for (int a = 0; a < partition.num_robots; ++a) {
    views.push_back(MakeRobotView(graph, partition, a));
    max_degree = std::max(max_degree, views.back().neighbours.size());
  }
  EXPECT_DOUBLE_EQ(RobotGraphSparsity(views), static_cast<double>(max_degree) / partition.num_robots);
}

/// P(X > k) for X ~ Poisson(mean), summed in log space.
double PoissonTail(double mean, double k) {
  double cdf = 0.0;
  for (int j = 0; j <= static_cast<int>(k); ++j) cdf += std::exp(j * std::log(mean) - mean - std::lgamma(j + 1.0));
  return 1.0 - cdf;
}

TEST(DelayBound, IsZeroWithoutAWindowInSimulation) {
  EXPECT_EQ(DelayBound(5, 1000.0, 0.0, false), 0.0);
  EXPECT_EQ(DelayBound(1, 1000.0, 0.5, true), std::ceil(500.0 + 3.0 * std::sqrt(500.0)));
}

TEST(DelayBound, AddsTheUpdatesInFlightOnConcurrentExecutors) {
  for (int robots : {1, 3, 5}) {
    EXPECT_EQ(DelayBound(robots, 100.0, 0.0, true), robots - 1.0);
    EXPECT_EQ(DelayBound(robots, 100.0, 0.1, true) - DelayBound(robots, 100.0, 0.1, false), robots - 1.0);
  }
}

TEST(DelayBound, CoversTheUpdatesOfOneWindowWithHighProbability) {
  for (int robots : {1, 3, 5})
    for (double rate : {1.0, 10.0, 100.0})
      for (double window : {0.02, 0.1, 0.5, 1.0}) {
        const double mean = robots * rate * window;
        const double B = DelayBound(robots, rate, window, false);
        SCOPED_TRACE("mean updates per window " + std::to_string(mean) + ", B " + std::to_string(B));
        EXPECT_GE(B, mean);
        EXPECT_EQ(B, std::floor(B)) << "B counts updates";
        EXPECT_LE(PoissonTail(mean, B), kMaxPoissonTail);
      }
  // Monotone in every input.
  EXPECT_LT(DelayBound(3, 10.0, 0.1, false), DelayBound(3, 10.0, 0.3, false));
  EXPECT_LT(DelayBound(3, 10.0, 0.1, false), DelayBound(3, 30.0, 0.1, false));
  EXPECT_LT(DelayBound(3, 10.0, 0.1, false), DelayBound(5, 10.0, 0.1, false));
}

TEST(DescribeStep, NamesTheInputs) {
  StepSizeInputs in = Inputs(2.0, 0.4, 12.0);
  const std::string text = DescribeStep(TheoremOneStep(in), in);
  for (const char* word : {"gamma", "L = 2", "rho = 0.4", "B = 12"}) EXPECT_NE(text.find(word), std::string::npos) << word;
}

// step_size.h takes alpha = 1 because ||Retr_Y(V) - Y|| <= ||V|| for the polar retraction and a
// tangent V. Check it over random points, directions and lengths (small to far beyond pi).
TEST(PolarRetraction, MovesNoFartherThanTheTangentStep) {
  std::mt19937 rng(20240611);
  SCOPED_TRACE("seed 20240611");
  std::uniform_int_distribution<int> pick_d(2, 3), pick_extra(0, 3);
  std::uniform_real_distribution<double> log_scale(-4.0, 2.0);
  double worst_ratio = 0.0;
  for (int trial = 0; trial < kRetractionTrials; ++trial) {
    const int d = pick_d(rng);
    const int r = d + pick_extra(rng);
    const Matrix Y = RandomStiefel(r, d, rng);
    Matrix V = StiefelTangentProjection(Y, Matrix::NullaryExpr(r, d, [&] { return std::normal_distribution<double>()(rng); }));
    V *= std::pow(10.0, log_scale(rng)) / V.norm();
    const double moved = (StiefelRetraction(Y, V) - Y).norm();
    worst_ratio = std::max(worst_ratio, moved / V.norm());
    ASSERT_LE(moved, V.norm() * (1.0 + kRetractionSlack)) << "trial " << trial << " r " << r << " d " << d;
  }
  ::testing::Test::RecordProperty("worst_ratio", std::to_string(worst_ratio));
}

TEST(PolarRetraction, InPlaceLiftedRetractionMovesNoFartherThanTheStep) {
  // The version the local stepper uses (polar factor via a d x d eigendecomposition).
  std::mt19937 rng(77);
  SCOPED_TRACE("seed 77");
  for (int trial = 0; trial < kRetractionTrials / 10; ++trial) {
    const int d = 2 + trial % 2;
    Matrix X = RandomLiftedPoint(5, d, 4, rng);
    const Matrix V = RandomLiftedTangent(X, d, rng);
    const double scale = std::pow(10.0, -3.0 + 5.0 * (trial % 7) / 6.0) / V.norm();
    const Matrix X0 = X;
    LiftedRetractionInPlace(&X, V, scale, d);
    ASSERT_LE((X - X0).norm(), scale * V.norm() * (1.0 + kRetractionSlack)) << "trial " << trial;
    EXPECT_LE(LiftedStiefelError(X, d), 1e-10);
  }
}

}  // namespace
}  // namespace asapp
