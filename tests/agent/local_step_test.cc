// The local update rule against the test's own dense implementation of preconditioned
// Riemannian gradient descent (one robot, no delay), and its descent property.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "asapp/geometry/lifted.h"
#include "asapp/geometry/stiefel.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/partition.h"
#include "asapp/problem/local_problem.h"
#include "asapp/problem/sparse_product.h"
#include "asapp/solver/local_gradient_step.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

constexpr double kIterateTolerance = 1e-9;
constexpr int kSteps = 20;

/// Robot 0 of two on `graph`, its own and its neighbour's poses lifted from the initial estimate.
struct RobotZeroOfTwo {
  explicit RobotZeroOfTwo(const PoseGraph& graph)
      : view(MakeRobotView(graph, PartitionContiguous(graph.num_poses(), 2), 0)), local(view) {
    std::mt19937 rng(9);
    const Matrix lift = RandomStiefel(5, graph.dim(), rng);
    Poses own, neighbours;
    for (std::size_t i : view.own_poses) own.push_back(graph.initial_estimate()[i]);
    for (std::size_t i : view.neighbour_poses) neighbours.push_back(graph.initial_estimate()[i]);
    X0 = LiftPoses(own, lift);
    Xhat = LiftPoses(neighbours, lift);
  }
  RobotView view;
  LocalProblem local;
  Matrix X0, Xhat;
};

/// Tangent projection written out: per pose, V_Y - Y sym(Y^T V_Y); translations unchanged.
Matrix DenseProject(const Matrix& X, const Matrix& V, int d) {
  Matrix P = V;
  for (Index k = 0; k < X.cols() / (d + 1); ++k) {
    const Index c = k * (d + 1);
    const Matrix Y = X.middleCols(c, d);
    const Matrix S = Y.transpose() * V.middleCols(c, d);
    P.middleCols(c, d) = V.middleCols(c, d) - Y * (0.5 * (S + S.transpose()));
  }
  return P;
}

/// Dense reference: one step X <- Retr_X(-gamma Proj_X(grad (Q + delta I)^{-1})), grad the
/// projected 2 X Q, with the Stiefel blocks retracted by their polar factor (SVD). A robot without
/// neighbours, preconditioned, holds its first pose: its gradient columns are dropped and its rows
/// and columns of Q + delta I keep only their diagonal (`anchored`).
Matrix DenseStep(const Matrix& X, const Matrix& Q, double delta, double gamma, bool precondition, int d,
                 bool anchored = false) {
  Matrix grad = DenseProject(X, 2.0 * X * Q, d);
  Matrix A = Q + delta * Matrix::Identity(Q.rows(), Q.cols());
  if (precondition && anchored) {
    const Index a = d + 1, rest = Q.cols() - a;
    grad.leftCols(a).setZero();
    A.topRightCorner(a, rest).setZero();
    A.bottomLeftCorner(rest, a).setZero();
    const Vector diag = A.topLeftCorner(a, a).diagonal();
    A.topLeftCorner(a, a) = diag.asDiagonal();
  }
  const Matrix D = precondition ? DenseProject(X, grad * A.inverse(), d) : grad;
  Matrix Z = X;
  for (Index k = 0; k < X.cols() / (d + 1); ++k) {
    const Index c = k * (d + 1);
    const Matrix Y = X.middleCols(c, d);
    const Matrix eta = D.middleCols(c, d);
    Eigen::JacobiSVD<Matrix> svd(Y - gamma * eta, Eigen::ComputeThinU | Eigen::ComputeThinV);
    Z.middleCols(c, d) = svd.matrixU() * svd.matrixV().transpose();
    Z.col(c + d) = X.col(c + d) - gamma * D.col(c + d);
  }
  return Z;
}

class LocalStepTest : public ::testing::TestWithParam<std::tuple<std::string, bool>> {};

TEST_P(LocalStepTest, MatchesDenseReferenceForOneRobot) {
  const auto [file, precondition] = GetParam();
  const PoseGraph graph = ReadG2o(testing::DataPath(file));
  const Partition partition = PartitionContiguous(graph.num_poses(), 1);
  const RobotView view = MakeRobotView(graph, partition, 0);
  const LocalProblem local(view);
  LocalStepOptions options;
  options.precondition = precondition;
  options.step = precondition ? 0.2 : 1e-4;
  options.safeguard = false;  // the reference is the plain rule
  LocalGradientStepper stepper;
  std::string message;
  ASSERT_TRUE(stepper.Initialize(local, options, &message)) << message;
  const Matrix Q = Matrix(local.Q_aa());
  const double delta = options.precond_delta_relative * Q.diagonal().maxCoeff();
  std::mt19937 rng(5);
  SCOPED_TRACE("seed 5, " + file);
  Matrix X = RandomLiftedPoint(5, graph.dim(), static_cast<Index>(graph.num_poses()), rng);
  Matrix X_ref = X;
  const Matrix none(5, 0);
  for (int k = 0; k < kSteps; ++k) {
    stepper.Step(none, &X);
    X_ref = DenseStep(X_ref, Q, delta, options.step, precondition, graph.dim(), /*anchored=*/true);
    ASSERT_LE((X - X_ref).norm(), kIterateTolerance * X_ref.norm()) << "step " << k;
  }
  EXPECT_LE(LiftedStiefelError(X, graph.dim()), 1e-12);
}

// A team of one converges like a centralized local search: from its own odometry chain, the
// preconditioned safeguarded step (0.5) reaches the certified optimum of the bundled graphs
// (pinned in tests/solver/certifying_solver_test.cc), with its first pose held. Without the
// anchor the preconditioned direction was mostly gauge and tiny_2d stalled at gradnorm ~2.
TEST(LocalStepAlone, ATeamOfOneReachesTheCertifiedOptimum) {
  const std::vector<std::pair<std::string, double>> cases = {{"tiny_2d.g2o", 0.484927945417171},
                                                             {"tiny_3d.g2o", 5.35349610672869}};
  for (const auto& [file, f_star] : cases) {
    SCOPED_TRACE(file);
    const PoseGraph graph = ReadG2o(testing::DataPath(file));
    const RobotView view = MakeRobotView(graph, PartitionContiguous(graph.num_poses(), 1), 0);
    const LocalProblem local(view);
    LocalStepOptions options;
    options.step = 0.5;
    LocalGradientStepper stepper;
    ASSERT_TRUE(stepper.Initialize(local, options, nullptr));
    std::mt19937 rng(3);
    const Matrix lift = RandomStiefel(5, graph.dim(), rng);
    Matrix X = LiftPoses(graph.initial_estimate(), lift);
    const Matrix first_pose = X.leftCols(graph.dim() + 1);
    const Matrix none(5, 0);
    double gradnorm = stepper.GradientNorm(X, none);
    int updates = 0;
    for (; updates < 1000 && gradnorm > 1e-5; ++updates) gradnorm = stepper.Step(none, &X).gradnorm;
    // 1e-5 is ~1e-8 of the starting gradnorm (578 on tiny_2d); the safeguard's test stops the
    // iterate near 1e-6, at the rounding of the local cost change.
    EXPECT_LE(gradnorm, 1e-5) << "after " << updates << " updates";
    EXPECT_LT(updates, 100);
    EXPECT_NEAR(local.Cost(X, none), f_star, 1e-9 * f_star);
    EXPECT_LE((X.leftCols(graph.dim() + 1) - first_pose).norm(), 1e-12) << "the anchor moved";
  }
}

// The safeguard never raises the local cost and does make progress. Robot 0 of two, its
// neighbour's separators fixed at the lifted initial estimate.
TEST_P(LocalStepTest, DecreasesTheCostFromTheInitialEstimate) {
  const auto [file, precondition] = GetParam();
  const PoseGraph graph = ReadG2o(testing::DataPath(file));
  const RobotZeroOfTwo robot(graph);
  const LocalProblem& local = robot.local;
  const Matrix& Xhat = robot.Xhat;
  LocalStepOptions options;
  options.precondition = precondition;
  options.step = precondition ? 0.2 : 1e-4;
  LocalGradientStepper stepper;
  ASSERT_TRUE(stepper.Initialize(local, options, nullptr));
  Matrix X = robot.X0;
  const double initial = local.Cost(X, Xhat);
  double previous = initial;
  int accepted = 0;
  for (int k = 0; k < kSteps; ++k) {
    const LocalStepResult r = stepper.Step(Xhat, &X);
    const double cost = local.Cost(X, Xhat);
    EXPECT_LE(cost, previous + 1e-12 * std::abs(previous)) << "step " << k;
    accepted += r.step > 0.0 ? 1 : 0;
    previous = cost;
  }
  EXPECT_GE(accepted, kSteps / 2);
  EXPECT_LT(previous, initial - 1e-6 * std::abs(initial)) << "no progress from " << initial;
}

// Momentum never costs more than the plain safeguarded step promises: the local cost never
// rises (a worse extrapolated result restarts from X_a), the iterate stays on the manifold, and
// on a fixed local problem it reaches a lower cost than plain steps in the same number of
// updates (the local problem is a smooth quadratic on a product of Stiefel manifolds).
TEST(LocalStepMomentum, KeepsTheCostFallingAndOnTheManifold) {
  for (const char* file : {"tiny_2d.g2o", "tiny_3d.g2o"}) {
    SCOPED_TRACE(file);
    const PoseGraph graph = ReadG2o(testing::DataPath(file));
    const RobotZeroOfTwo robot(graph);
    const LocalProblem& local = robot.local;
    const Matrix& Xhat = robot.Xhat;
    double final_cost[2] = {0.0, 0.0};
    for (int with_momentum = 0; with_momentum < 2; ++with_momentum) {
      LocalStepOptions options;
      options.step = 0.05;  // short: plain steps crawl, momentum has room to help
      options.momentum = with_momentum == 1;
      LocalGradientStepper stepper;
      ASSERT_TRUE(stepper.Initialize(local, options, nullptr));
      Matrix X = robot.X0;
      double previous = local.Cost(X, Xhat);
      for (int k = 0; k < kSteps; ++k) {
        stepper.Step(Xhat, &X);
        const double cost = local.Cost(X, Xhat);
        EXPECT_LE(cost, previous + 1e-12 * std::abs(previous)) << "momentum " << with_momentum << ", step " << k;
        previous = cost;
      }
      const int d = graph.dim();
      for (Index c = 0; c < X.cols(); c += d + 1) {
        const Matrix Y = X.middleCols(c, d);
        EXPECT_LT((Y.transpose() * Y - Matrix::Identity(d, d)).norm(), 1e-10);
      }
      final_cost[with_momentum] = previous;
    }
    EXPECT_LT(final_cost[1], final_cost[0]) << "momentum made no progress over plain steps";
  }
}

// The safeguard's first trial: the constant step for plain gradient steps; for preconditioned
// ones min(step, gamma*), gamma* = <grad, eta> / (2 <eta, eta Q_aa>) minimising the cost along
// the straight line (here from the test's own dense products), except right after an update
// that took the full step at once. Robot 0 of two, its neighbour's separators fixed at the
// lifted initial estimate; step options far too long, then short enough to be taken whole.
TEST_P(LocalStepTest, SafeguardStartsAtTheLineMinimiser) {
  const auto [file, precondition] = GetParam();
  const PoseGraph graph = ReadG2o(testing::DataPath(file));
  const int d = graph.dim();
  const RobotView view = MakeRobotView(graph, PartitionContiguous(graph.num_poses(), 2), 0);
  const LocalProblem local(view);
  const Matrix Q = Matrix(local.Q_aa());
  const std::vector<double> steps = precondition ? std::vector<double>{4.0, 0.01} : std::vector<double>{0.01, 1e-5};
  for (std::size_t case_index = 0; case_index < steps.size(); ++case_index) {
    const double step = steps[case_index];
    const bool long_step = case_index == 0;
    SCOPED_TRACE("step " + std::to_string(step));
    LocalStepOptions options;
    options.precondition = precondition;
    options.step = step;
    LocalGradientStepper stepper;
    ASSERT_TRUE(stepper.Initialize(local, options, nullptr));
    std::mt19937 rng(9);
    Poses neighbours;
    for (std::size_t i : view.neighbour_poses) neighbours.push_back(graph.initial_estimate()[i]);
    const Matrix Xhat = LiftPoses(neighbours, RandomStiefel(5, d, rng));
    Matrix X = RandomLiftedPoint(5, d, static_cast<Index>(view.own_poses.size()), rng);
    const Matrix A = Q + options.precond_delta_relative * Q.diagonal().maxCoeff() * Matrix::Identity(Q.rows(), Q.cols());
    int backtracks = 0, held = 0;
    bool full_step_held = false;
    for (int k = 0; k < kSteps; ++k) {
      const Matrix grad = DenseProject(X, 2.0 * (X * Q + Xhat * Matrix(local.Q_as()).transpose()), d);
      const Matrix eta = precondition ? DenseProject(X, grad * A.inverse(), d) : grad;
      const double curvature = eta.cwiseProduct(eta * Q).sum();
      EXPECT_NEAR(QuadraticForm(eta, local.Q_aa()), curvature, 1e-9 * (eta * Q).norm() * eta.norm());
      const double line_min = grad.cwiseProduct(eta).sum() / (2.0 * curvature);
      const double start = precondition && !full_step_held ? std::min(step, line_min) : step;
      const LocalStepResult r = stepper.Step(Xhat, &X);
      if (r.gradnorm < 1e-6) break;  // converged: no decrease left above rounding
      ASSERT_GT(r.step, 0.0) << "update " << k;
      EXPECT_NEAR(r.step, start * std::pow(0.5, r.backtracks), 1e-9 * start) << "update " << k;
      backtracks += r.backtracks;
      full_step_held = r.backtracks == 0 && r.step == step;
      held += full_step_held ? 1 : 0;
    }
    if (long_step && precondition) {
      EXPECT_LE(backtracks, kSteps / 4) << "the line minimiser is mostly taken at once";
    }
    if (!long_step) {
      EXPECT_GT(held, kSteps / 2) << "a short step is taken whole";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(TinyGraphs, LocalStepTest,
                         ::testing::Combine(::testing::Values("tiny_2d.g2o", "tiny_3d.g2o"), ::testing::Bool()));

}  // namespace
}  // namespace asapp
