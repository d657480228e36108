// The MLE cost (evaluation.h, via the connection Laplacian) against closed forms computed by hand
// on tiny graphs, 2D and 3D. The benchmark graphs are checked in cost_dataset_test.cc.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <string>

#include "asapp/geometry/lifted.h"
#include "asapp/geometry/rotation.h"
#include "asapp/problem/evaluation.h"
#include "asapp/problem/lifted_problem.h"
#include "problem/random_graph.h"

namespace asapp {
namespace {

using testing::SeedLabel;

constexpr double kHandTolerance = 1e-12;    // closed forms, absolute on costs of order 1
constexpr double kPi = 3.14159265358979323846;

RelativeMeasurement Edge(std::size_t i, std::size_t j, const Matrix& R, const Vector& t, double kappa, double tau) {
  RelativeMeasurement m;
  m.i = i;
  m.j = j;
  m.R = R;
  m.t = t;
  m.kappa = kappa;
  m.tau = tau;
  return m;
}

Vector Vec(std::initializer_list<double> v) {
  Vector out(static_cast<Index>(v.size()));
  Index k = 0;
  for (double x : v) out(k++) = x;
  return out;
}

Matrix Rx(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix(); }
Matrix Ry(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix(); }
Matrix Rz(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

// ||R - R Rot(a)||_F^2 = ||I - Rot(a)||_F^2 = 4 (1 - cos a), in 2D and 3D.
double ChordalSq(double a) { return 4.0 * (1.0 - std::cos(a)); }

// Checks MleCost and the lifted cost (r = 5, random lift) against a closed-form value.
void ExpectCost(const PoseGraph& graph, const Poses& poses, double expected) {
  EXPECT_NEAR(MleCost(graph, poses), expected, kHandTolerance);
  std::mt19937 rng(1);
  const Matrix X = LiftPoses(poses, RandomLift(5, graph.dim(), rng));
  EXPECT_NEAR(LiftedProblem(graph).Cost(X), expected, kHandTolerance) << "lifted cost, r = 5";
}

// No factor 1/2: one edge, unit weights, a unit translation error costs exactly 1.
TEST(MleCost, HasNoFactorOneHalf) {
  const PoseGraph graph =
      testing::MakeGraph(2, 2, {Edge(0, 1, Matrix::Identity(2, 2), Vec({1.0, 0.0}), 1.0, 1.0)});
  ExpectCost(graph, {Pose::Identity(2), Pose{Matrix::Identity(2, 2), Vec({2.0, 0.0})}}, 1.0);
}

// T0 = (Rot(pi/2), (1, 0)), T1 = (Rot(pi/2 + 0.4), (0, 2)); measured Rot(0.4 + 0.3), (1.5, 1).
// Rotation: R1 - R0 Rtilde = Rot(pi/2 + 0.4)(I - Rot(0.3)). Translation: t1 - t0 - R0 ttilde =
// (0, 2) - (1, 0) - (-1, 1.5) = (0, 0.5).
TEST(MleCost, MatchesHandComputedTwoPoses2D) {
  const PoseGraph graph = testing::MakeGraph(2, 2, {Edge(0, 1, Rotation2D(0.7), Vec({1.5, 1.0}), 2.0, 3.0)});
  const Poses poses = {Pose{Rotation2D(kPi / 2), Vec({1.0, 0.0})}, Pose{Rotation2D(kPi / 2 + 0.4), Vec({0.0, 2.0})}};
  ExpectCost(graph, poses, 2.0 * ChordalSq(0.3) + 3.0 * 0.25);
}

// Three poses, four edges (one reversed, one a loop closure):
//   e01 exact;
//   e12 rotation off by 0.1, translation off by (0, -0.2);
//   e02 rotation exact, translation off by (-0.5, 0);
//   e20 rotation exact; t0 - t2 - R2 ttilde = (-1, -1) - Rot(pi/2)(-1, 1.3) = (0.3, 0).
TEST(MleCost, MatchesHandComputedTriangle2D) {
  const Matrix I = Matrix::Identity(2, 2);
  const PoseGraph graph = testing::MakeGraph(
      2, 3,
      {Edge(0, 1, I, Vec({1.0, 0.0}), 1.0, 1.0), Edge(1, 2, Rotation2D(kPi / 2 + 0.1), Vec({0.0, 1.2}), 5.0, 0.5),
       Edge(0, 2, Rotation2D(kPi / 2), Vec({1.5, 1.0}), 1.5, 2.0),
       Edge(2, 0, Rotation2D(-kPi / 2), Vec({-1.0, 1.3}), 1.0, 4.0)});
  const Poses poses = {Pose{I, Vec({0.0, 0.0})}, Pose{I, Vec({1.0, 0.0})},
                       Pose{Rotation2D(kPi / 2), Vec({1.0, 1.0})}};
  ExpectCost(graph, poses, 5.0 * ChordalSq(0.1) + 0.5 * 0.04 + 2.0 * 0.25 + 4.0 * 0.09);
}

// T0 = (Rz(pi/2), (1, 2, 3)), T1 = (Rz(pi/2) Rx(0.7), 0); measured Rx(0.7) Ry(0.25), (1, 1, -1).
// Rotation: R1 - R0 Rtilde = R1 (I - Ry(0.25)). Translation: 0 - (1, 2, 3) - Rz(pi/2)(1, 1, -1) =
// -(1, 2, 3) - (-1, 1, -1) = (0, -3, -2), squared norm 13.
TEST(MleCost, MatchesHandComputedTwoPoses3D) {
  const PoseGraph graph = testing::MakeGraph(3, 2, {Edge(0, 1, Rx(0.7) * Ry(0.25), Vec({1.0, 1.0, -1.0}), 0.5, 0.1)});
  const Poses poses = {Pose{Rz(kPi / 2), Vec({1.0, 2.0, 3.0})}, Pose{Rz(kPi / 2) * Rx(0.7), Vec({0.0, 0.0, 0.0})}};
  ExpectCost(graph, poses, 0.5 * ChordalSq(0.25) + 0.1 * 13.0);
}

// T0 = identity, T1 = (Rz(pi/2), (1, 0, 0)), T2 = (Rz(pi/2) Rx(pi/2), (1, 1, 0)).
//   e01: rotation Rz(pi/2 + 0.2), off by 0.2 about z; translation exact.
//   e12: rotation exact; t2 - t1 - Rz(pi/2)(1, 0, 0.5) = (0, 1, 0) - (0, 1, 0.5) = (0, 0, -0.5).
//   e20 (reversed): Rtilde = R2^T Ry(0.5), so R0 - R2 Rtilde = I - Ry(0.5); ttilde = R2^T (-t2 - e)
//   with e = (0.1, 0.2, 0.3), so t0 - t2 - R2 ttilde = e.
TEST(MleCost, MatchesHandComputedThreePoses3D) {
  const Matrix R2 = Rz(kPi / 2) * Rx(kPi / 2);
  const Vector t2 = Vec({1.0, 1.0, 0.0}), e = Vec({0.1, 0.2, 0.3});
  const PoseGraph graph = testing::MakeGraph(
      3, 3,
      {Edge(0, 1, Rz(kPi / 2 + 0.2), Vec({1.0, 0.0, 0.0}), 3.0, 1.0),
       Edge(1, 2, Rx(kPi / 2), Vec({1.0, 0.0, 0.5}), 1.0, 2.0),
       Edge(2, 0, R2.transpose() * Ry(0.5), R2.transpose() * (-t2 - e), 1.0, 1.0)});
  const Poses poses = {Pose::Identity(3), Pose{Rz(kPi / 2), Vec({1.0, 0.0, 0.0})}, Pose{R2, t2}};
  ExpectCost(graph, poses, 3.0 * ChordalSq(0.2) + 2.0 * 0.25 + ChordalSq(0.5) + (0.01 + 0.04 + 0.09));
}

// The Laplacian is symmetric positive semidefinite and the cost is invariant under a global rigid
// motion (the gauge) and under the choice of lift.
TEST(MleCost, IsInvariantUnderGlobalRigidMotionAndLift) {
  for (int d : {2, 3}) {
    const unsigned seed = 40u + static_cast<unsigned>(d);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    const std::size_t n = 8;
    const PoseGraph graph = testing::MakeGraph(d, n, testing::RandomMeasurements(d, n, 6, rng));
    const Poses poses = testing::RandomPoses(d, n, rng, 2.0);
    const double f = MleCost(graph, poses);
    const Pose G = testing::RandomPose(d, rng, 10.0);
    Poses moved;
    for (const Pose& p : poses) moved.push_back(G * p);
    EXPECT_NEAR(MleCost(graph, moved), f, 1e-10 * f);
    const Matrix X = LiftPoses(poses, RandomLift(5, d, rng));
    EXPECT_NEAR(LiftedProblem(graph).Cost(X), f, 1e-10 * f);
    const Matrix Q = Matrix(LiftedProblem(graph).Q());
    EXPECT_LE((Q - Q.transpose()).norm(), 1e-12 * Q.norm());
    EXPECT_GE(Eigen::SelfAdjointEigenSolver<Matrix>(Q).eigenvalues().minCoeff(), -1e-10 * Q.norm());
  }
}

}  // namespace
}  // namespace asapp
