// RobotCertificate, one robot per thread on a barrier link (tests/solver/threaded_link.h): every
// robot ends with the same lambda_min and verdict as the in-process team (VerifyTeam) and the
// centralized certificate at the same X; the robots' eigenvector blocks side by side are the
// team's; the per-robot escape gives every robot the same verdict and step.
#include "asapp/solver/robot_certificate.h"

#include <gtest/gtest.h>

#include <random>
#include <thread>

#include "asapp/geometry/lifted.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/twisted_ring.h"
#include "asapp/problem/lifted_problem.h"
#include "asapp/solver/certificate.h"
#include "asapp/solver/certifying_solver.h"
#include "team_setup.h"
#include "testing/test_util.h"
#include "threaded_link.h"

namespace asapp {
namespace {

struct RobotRuns {
  std::vector<TeamVerification> verifications;
  std::vector<TeamEscape> escapes;
  std::vector<Matrix> escaped;
};

// Every robot verifies its block of the team vector X (and escapes when `escape`) on its thread.
RobotRuns RunRobots(testing::TeamSetup& s, const Matrix& X_team, bool escape, const TeamVerifyOptions& options = {}) {
  const int n = s.partition.num_robots;
  testing::ThreadedBoard board(s.views, s.graph.dim());
  RobotRuns runs;
  runs.verifications.resize(static_cast<std::size_t>(n));
  runs.escapes.resize(static_cast<std::size_t>(n));
  runs.escaped.resize(static_cast<std::size_t>(n));
  std::vector<std::thread> threads;
  for (int a = 0; a < n; ++a) {
    threads.emplace_back([&, a] {
      testing::ThreadedLink link(board, a);
      RobotCertificate c(*s.problems[static_cast<std::size_t>(a)], s.views[static_cast<std::size_t>(a)], n, link);
      const Matrix X_a = X_team.middleCols(s.team->offset(a), s.team->cols(a));
      const auto k = static_cast<std::size_t>(a);
      runs.verifications[k] = VerifyRobot(c, a, X_a, options);
      if (escape)
        runs.escapes[k] = EscapeSaddleRobot(c, X_a, runs.verifications[k].eigenvector, runs.verifications[k].lambda_min,
                                            &runs.escaped[k]);
    });
  }
  for (std::thread& t : threads) t.join();
  return runs;
}

// The twisted start at rank 2, polished to its critical point (a saddle) by the team's trust region.
Matrix TwistedCriticalPoint(const TwistedRing& ring, testing::TeamSetup& s) {
  std::mt19937 rng(4);
  Matrix X = testing::ToTeam(s, LiftPoses(ring.start, RandomLift(2, 2, rng)));
  RtrOptions rtr;
  rtr.gradient_tolerance = 1e-9;
  MinimizeTrustRegion(*s.team, rtr, &X);
  return X;
}

void ExpectSameOnEveryRobot(const RobotRuns& runs, const TeamVerification& team) {
  for (std::size_t a = 0; a < runs.verifications.size(); ++a) {
    SCOPED_TRACE("robot " + std::to_string(a));
    const TeamVerification& v = runs.verifications[a];
    ASSERT_TRUE(v.converged) << v.message;
    EXPECT_EQ(v.certified, team.certified);
    EXPECT_EQ(v.iterations, runs.verifications[0].iterations);
    EXPECT_EQ(v.lambda_min, runs.verifications[0].lambda_min) << "bitwise: the same sums everywhere";
    EXPECT_NEAR(v.lambda_min, team.lambda_min, 1e-9 * team.scale);
    EXPECT_EQ(v.eta, team.eta);
  }
}

TEST(RobotCertificate, EveryRobotCertifiesTheOptimumLikeTheTeam) {
  PoseGraph graph = ReadG2o(testing::DataPath("sim5/graph.g2o"));
  const CertifySummary certified = SolveCertified(graph, CertifyOptions{});
  ASSERT_TRUE(certified.certified);
  const Partition partition = PartitionGraph(graph, 5);  // its symbol keys name 5 robots
  auto s = testing::MakeTeam(std::move(graph), partition);
  std::mt19937 rng(2);
  const Matrix X = LiftPoses(certified.poses, RandomLift(5, s->graph.dim(), rng));
  const TeamVerification team = VerifyTeam(*s->team, testing::ToTeam(*s, X));
  ASSERT_TRUE(team.certified) << BriefReport(team);
  const RobotRuns runs = RunRobots(*s, testing::ToTeam(*s, X), /*escape=*/false);
  ExpectSameOnEveryRobot(runs, team);
  // The centralized certificate at the same X.
  LiftedProblem problem(s->graph.dim(), s->graph.num_poses(), s->graph.measurements());
  const CertificateResult c = CertificateVerifier(s->graph.dim(), problem.Q()).Verify(X);
  EXPECT_NEAR(runs.verifications[0].lambda_min, c.lambda_min, 1e-8 * team.scale);
}

TEST(RobotCertificate, EveryRobotFindsTheSaddleAndEscapesTogether) {
  const TwistedRing ring = MakeTwistedRing();
  auto s = testing::MakeTeam(ring.graph, PartitionGraph(ring.graph, 3));
  const Matrix X = TwistedCriticalPoint(ring, *s);
  const TeamVerification team = VerifyTeam(*s->team, X);
  ASSERT_TRUE(team.converged) << BriefReport(team);
  ASSERT_FALSE(team.certified);
  const RobotRuns runs = RunRobots(*s, X, /*escape=*/true);
  ExpectSameOnEveryRobot(runs, team);
  // The robots' eigenvector blocks form a unit vector of the team.
  double squared = 0.0;
  for (const TeamVerification& v : runs.verifications) squared += v.eigenvector.squaredNorm();
  EXPECT_NEAR(squared, 1.0, 1e-10);
  Matrix next(3, X.cols());
  for (std::size_t a = 0; a < runs.escapes.size(); ++a) {
    SCOPED_TRACE("robot " + std::to_string(a));
    ASSERT_TRUE(runs.escapes[a].escaped);
    EXPECT_EQ(runs.escapes[a].step, runs.escapes[0].step);
    EXPECT_LT(runs.escapes[a].cost_after, runs.escapes[a].cost_before);
    ASSERT_EQ(runs.escaped[a].rows(), 3);
    next.middleCols(s->team->offset(static_cast<int>(a)), s->team->cols(static_cast<int>(a))) = runs.escaped[a];
  }
  EXPECT_NEAR(s->team->Cost(next), runs.escapes[0].cost_after, 1e-9 * (1.0 + runs.escapes[0].cost_after));
  EXPECT_NEAR(LiftedStiefelError(next, 2), 0.0, 1e-10);
}

}  // namespace
}  // namespace asapp

namespace asapp {
namespace {

// An eta loose enough to pass the twisted point's negative eigenvalue: the scale test (team
// sums of ||X||^2 and f) still calls it a saddle, on the in-process team and on every robot alike;
// with the test off, the team would "certify" it.
TEST(RobotCertificate, ScaleTestFindsTheSaddleALooseEtaPasses) {
  const TwistedRing ring = MakeTwistedRing();
  auto s = testing::MakeTeam(ring.graph, PartitionGraph(ring.graph, 3));
  const Matrix X = TwistedCriticalPoint(ring, *s);
  const TeamVerification strict = VerifyTeam(*s->team, X);
  ASSERT_TRUE(strict.converged);
  ASSERT_LT(strict.lambda_min, 0.0);
  TeamVerifyOptions loose;
  loose.eta_relative = 10.0 * -strict.lambda_min / strict.scale;
  TeamVerifyOptions off = loose;
  off.saddle_cost_relative = 0.0;
  const TeamVerification fooled = VerifyTeam(*s->team, X, off);
  ASSERT_TRUE(fooled.converged);
  EXPECT_TRUE(fooled.certified) << "eta alone passes the twist";
  EXPECT_FALSE(fooled.scale_saddle);
  const TeamVerification team = VerifyTeam(*s->team, X, loose);
  ASSERT_TRUE(team.converged);
  EXPECT_FALSE(team.certified);
  EXPECT_TRUE(team.scale_saddle) << team.message;
  const RobotRuns runs = RunRobots(*s, X, /*escape=*/true, loose);
  ExpectSameOnEveryRobot(runs, team);
  for (std::size_t a = 0; a < runs.escapes.size(); ++a) {
    SCOPED_TRACE("robot " + std::to_string(a));
    EXPECT_TRUE(runs.verifications[a].scale_saddle);
    ASSERT_TRUE(runs.escapes[a].escaped);
    EXPECT_LT(runs.escapes[a].cost_after, runs.escapes[a].cost_before);
  }
}

}  // namespace
}  // namespace asapp
