// The refinement's two-level preconditioner (TeamObjective::UseCoarseLevel): symmetric and
// positive definite on the tangent space, a real correction on top of block Jacobi, its traffic,
// RTR with it still reaches the certified optimum, and on a long corridor split among many robots
// (the case block Jacobi alone is slow on) it needs far fewer tCG iterations.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "asapp/geometry/lifted.h"
#include "asapp/geometry/rotation.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/solver/certifying_solver.h"
#include "asapp/solver/chordal_initialization.h"
#include "asapp/solver/team_objective.h"
#include "team_setup.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

constexpr int kRank = 5;

using testing::TeamSetup;
using testing::ToTeam;

double Dot(const Matrix& A, const Matrix& B) { return A.cwiseProduct(B).sum(); }

// A 2D corridor: `poses` poses along a gently curving line, odometry with noise, and a closure
// from pose i to i + 3 every 40 poses: long, weakly closed (the kitti-like case).
PoseGraph Corridor(std::size_t poses, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<double> heading(poses), x(poses), y(poses);
  for (std::size_t k = 1; k < poses; ++k) {
    heading[k] = heading[k - 1] + 0.02 * std::sin(0.05 * static_cast<double>(k));
    x[k] = x[k - 1] + std::cos(heading[k - 1]);
    y[k] = y[k - 1] + std::sin(heading[k - 1]);
  }
  auto edge = [&](std::size_t i, std::size_t j) {
    RelativeMeasurement m;
    m.i = i;
    m.j = j;
    const double dtheta = heading[j] - heading[i] + 0.01 * noise(rng);
    m.R = Rotation2D(dtheta);
    const double dx = x[j] - x[i], dy = y[j] - y[i], c = std::cos(heading[i]), s = std::sin(heading[i]);
    m.t = Vector(2);
    m.t << c * dx + s * dy + 0.02 * noise(rng), -s * dx + c * dy + 0.02 * noise(rng);
    m.kappa = 100.0;
    m.tau = 10.0;
    return m;
  };
  Measurements edges;
  for (std::size_t k = 0; k + 1 < poses; ++k) edges.push_back(edge(k, k + 1));
  for (std::size_t k = 0; k + 3 < poses; k += 40) edges.push_back(edge(k, k + 3));
  std::vector<std::uint64_t> ids(poses);
  for (std::size_t k = 0; k < poses; ++k) ids[k] = k;
  return PoseGraph(2, ids, edges);
}

TEST(TeamCoarseLevel, IsSymmetricPositiveDefiniteOnTheTangentSpaceAndCorrectsBlockJacobi) {
  for (const char* file : {"tiny_2d.g2o", "tiny_3d.g2o"}) {
    SCOPED_TRACE(file);
    PoseGraph graph = ReadG2o(testing::DataPath(file));
    const int d = graph.dim();
    auto s = testing::MakeTeam(std::move(graph), testing::InterleavedPartition(graph.num_poses(), 3));
    std::mt19937 rng(11);
    const Matrix X_global = RandomLiftedPoint(kRank, d, static_cast<Index>(s->graph.num_poses()), rng);
    const Matrix X = ToTeam(*s, X_global);
    const Matrix V = ToTeam(*s, RandomLiftedTangent(X_global, d, rng));  // ToTeam only permutes poses
    const Matrix W = ToTeam(*s, RandomLiftedTangent(X_global, d, rng));
    Matrix g, PV_jacobi;
    s->team->Linearize(X, &g);
    s->team->Precondition(V, &PV_jacobi);
    for (int levels : {1, 3}) {
      SCOPED_TRACE("levels " + std::to_string(levels));
      s->team->UseCoarseLevel(levels);
      EXPECT_TRUE(s->team->using_coarse_level());
      const std::uint64_t exchanges = s->team->traffic().exchanges;
      s->team->Linearize(X, &g);  // builds the coarse level at X
      EXPECT_EQ(s->team->traffic().exchanges, exchanges + 2);  // the iterate's and the coarse vectors'
      Matrix PV, PW;
      s->team->Precondition(V, &PV);
      s->team->Precondition(W, &PW);
      EXPECT_NEAR(Dot(V, PW), Dot(W, PV), 1e-9 * (std::abs(Dot(V, PW)) + 1.0));
      EXPECT_GT(Dot(V, PV), 0.0);
      EXPECT_GT(Dot(W, PW), 0.0);
      // The coarse correction is there: not block Jacobi's answer.
      EXPECT_GT((PV - PV_jacobi).norm(), 1e-6 * PV_jacobi.norm());
    }
    s->team->UseCoarseLevel(0);
    EXPECT_FALSE(s->team->using_coarse_level());
    Matrix PV;
    s->team->Linearize(X, &g);
    s->team->Precondition(V, &PV);
    EXPECT_LE((PV - PV_jacobi).norm(), 1e-12 * PV_jacobi.norm());
  }
}

TEST(TeamCoarseLevel, TrustRegionWithItReachesTheCertifiedOptimum) {
  for (const char* file : {"tiny_2d.g2o", "tiny_3d.g2o"}) {
    SCOPED_TRACE(file);
    PoseGraph graph = ReadG2o(testing::DataPath(file));
    const int d = graph.dim();
    auto s = testing::MakeTeam(std::move(graph), testing::InterleavedPartition(graph.num_poses(), 3));
    const CertifySummary certified = SolveCertified(s->graph, CertifyOptions{});
    ASSERT_TRUE(certified.certified);
    const Poses start = *ChordalInitialization(d, s->graph.num_poses(), s->graph.measurements());
    std::mt19937 rng(3);
    Matrix X = ToTeam(*s, LiftPoses(start, RandomLift(kRank, d, rng)));
    s->team->UseCoarseLevel(4);
    RtrOptions options;
    options.max_iterations = 100;
    options.gradient_tolerance = 1e-8;
    const RtrSummary summary = MinimizeTrustRegion(*s->team, options, &X);
    EXPECT_NEAR(summary.final_cost, certified.f_star, 1e-8 * certified.f_star) << summary.BriefReport();
    EXPECT_NEAR(LiftedStiefelError(X, d), 0.0, 1e-10);
  }
}

TEST(TeamCoarseLevel, NeedsFarFewerTcgIterationsOnALongCorridorSplitAmongManyRobots) {
  const PoseGraph graph = Corridor(600, 7);
  const Poses start = *ChordalInitialization(2, graph.num_poses(), graph.measurements());
  RtrOptions options;
  options.max_iterations = 200;
  options.max_inner_iterations = 1000;
  options.gradient_tolerance = 1e-6;
  options.relative_decrement_tolerance = 0.0;
  int tcg[2] = {0, 0};
  double cost[2] = {0.0, 0.0};
  for (int levels : {0, 4}) {
    auto s = testing::MakeTeam(graph, PartitionContiguous(graph.num_poses(), 8));
    std::mt19937 rng(5);
    Matrix X = ToTeam(*s, LiftPoses(start, RandomLift(kRank, 2, rng)));
    s->team->UseCoarseLevel(levels);
    const RtrSummary summary = MinimizeTrustRegion(*s->team, options, &X);
    ASSERT_EQ(summary.termination, RtrTerminationReason::kGradientTolerance) << summary.BriefReport();
    tcg[levels > 0 ? 1 : 0] = summary.inner_iterations;
    cost[levels > 0 ? 1 : 0] = summary.final_cost;
  }
  EXPECT_NEAR(cost[1], cost[0], 1e-8 * cost[0]);
  // Measured: block Jacobi alone and with 4 coarse levels (see the test output).
  std::printf("corridor 600 poses, 8 robots: tCG iterations %d (block Jacobi) -> %d (coarse levels 4)\n", tcg[0],
              tcg[1]);
  EXPECT_LT(tcg[1], tcg[0] / 2);
}

}  // namespace
}  // namespace asapp
