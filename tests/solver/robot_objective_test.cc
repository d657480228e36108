// RobotObjective, one robot per thread on a barrier link (tests/solver/threaded_link.h): every
// robot runs MinimizeTrustRegion on its own block and the team moves in lockstep (the same steps,
// the same cost bits on every robot) to the same iterate and cost as the in-process TeamObjective,
// the certified optimum; with and without the coarse level; and an agreed stop ends every robot
// at the same step.
#include "asapp/solver/robot_objective.h"

#include <gtest/gtest.h>

#include <random>
#include <thread>

#include "asapp/geometry/lifted.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/solver/certifying_solver.h"
#include "asapp/solver/chordal_initialization.h"
#include "team_setup.h"
#include "testing/test_util.h"
#include "threaded_link.h"

namespace asapp {
namespace {

constexpr int kRank = 5;

struct RobotRtr {
  std::vector<RtrSummary> summaries;
  std::vector<Matrix> blocks;
  std::vector<std::uint64_t> exchanges;
};

RtrOptions Options() {
  RtrOptions o;
  o.max_iterations = 100;
  o.gradient_tolerance = 1e-7;
  o.relative_decrement_tolerance = 0.0;
  o.relative_decrease_tolerance = 0.0;  // the gradient test alone ends a run
  return o;
}

// Every robot minimizes from its block of X_team on its thread; stop_after > 0: the robots agree
// (a team maximum) to stop after that many outer steps, robot 0 being the one that asks.
RobotRtr RunRobots(testing::TeamSetup& s, const Matrix& X_team, int levels, int stop_after = 0) {
  const int n = s.partition.num_robots;
  testing::ThreadedBoard board(s.views, s.graph.dim());
  RobotRtr runs;
  runs.summaries.resize(static_cast<std::size_t>(n));
  runs.blocks.resize(static_cast<std::size_t>(n));
  runs.exchanges.resize(static_cast<std::size_t>(n));
  std::vector<std::thread> threads;
  for (int a = 0; a < n; ++a) {
    threads.emplace_back([&, a] {
      const auto k = static_cast<std::size_t>(a);
      testing::ThreadedLink link(board, a);
      RobotObjective objective(*s.problems[k], s.views[k], n, link);
      std::string message;
      ASSERT_TRUE(objective.Setup(1e-6, &message)) << message;  // TeamSetup's delta
      objective.UseCoarseLevel(levels);
      RtrOptions o = Options();
      if (stop_after > 0)
        o.callback = [&, a](const RtrIterationSummary& it) {
          const bool mine = a == 0 && it.iteration >= stop_after;
          return objective.TeamMax(mine ? 1.0 : 0.0) == 0.0;
        };
      runs.blocks[k] = X_team.middleCols(s.team->offset(a), s.team->cols(a));
      runs.summaries[k] = MinimizeTrustRegion(objective, o, &runs.blocks[k]);
      runs.exchanges[k] = objective.exchanges();
    });
  }
  for (std::thread& t : threads) t.join();
  return runs;
}

class RobotObjectiveInLockstep : public ::testing::TestWithParam<int> {};

TEST_P(RobotObjectiveInLockstep, EveryRobotTakesTheTeamsStepsToTheCertifiedOptimum) {
  const int levels = GetParam();
  for (const char* file : {"sim5/graph.g2o", "tiny_3d.g2o"}) {
    SCOPED_TRACE(file);
    PoseGraph graph = ReadG2o(testing::DataPath(file));
    const int d = graph.dim();
    const Partition partition = testing::InterleavedPartition(graph.num_poses(), 3);
    auto s = testing::MakeTeam(std::move(graph), partition);
    const CertifySummary certified = SolveCertified(s->graph, CertifyOptions{});
    ASSERT_TRUE(certified.certified);
    const Poses start = *ChordalInitialization(d, s->graph.num_poses(), s->graph.measurements());
    std::mt19937 rng(4);
    const Matrix X0 = testing::ToTeam(*s, LiftPoses(start, RandomLift(kRank, d, rng)));

    // The in-process team from the same start.
    Matrix X_team = X0;
    s->team->UseCoarseLevel(levels);
    const RtrSummary team = MinimizeTrustRegion(*s->team, Options(), &X_team);
    ASSERT_EQ(team.termination, RtrTerminationReason::kGradientTolerance) << team.BriefReport();

    const RobotRtr runs = RunRobots(*s, X0, levels);
    for (std::size_t a = 0; a < runs.summaries.size(); ++a) {
      SCOPED_TRACE("robot " + std::to_string(a));
      const RtrSummary& r = runs.summaries[a];
      EXPECT_EQ(r.termination, RtrTerminationReason::kGradientTolerance) << r.BriefReport();
      EXPECT_EQ(r.iterations, runs.summaries[0].iterations) << "lockstep";
      EXPECT_EQ(r.inner_iterations, runs.summaries[0].inner_iterations) << "lockstep";
      EXPECT_EQ(r.final_cost, runs.summaries[0].final_cost) << "bitwise: the same sums on every robot";
      EXPECT_EQ(runs.exchanges[a], runs.exchanges[0]);
      EXPECT_NEAR(r.final_cost, certified.f_star, 1e-8 * certified.f_star);
      EXPECT_NEAR(r.final_cost, team.final_cost, 1e-9 * team.final_cost);
      // Its block is the team's block up to the rounding of differently ordered sums, which this
      // graph's soft modes amplify before gradnorm 1e-7 (measured: moving the team's own start by
      // 1e-13 moves its final iterate by 7.7e-4 with the coarse level, 7.4e-5 without; the
      // robots' blocks differ from the team's by 3e-4 relative with the coarse level).
      const Matrix& mine = runs.blocks[a];
      const Matrix theirs = X_team.middleCols(s->team->offset(static_cast<int>(a)), s->team->cols(static_cast<int>(a)));
      EXPECT_LE((mine - theirs).norm(), (levels > 0 ? 1e-3 : 1e-5) * (1.0 + theirs.norm()));
    }
    // The same number of trust-region steps as the team, give or take the rounding of one test.
    EXPECT_NEAR(runs.summaries[0].iterations, team.iterations, 1);
  }
}

INSTANTIATE_TEST_SUITE_P(BlockJacobiAndCoarse, RobotObjectiveInLockstep, ::testing::Values(0, 4));

TEST(RobotObjective, AnAgreedStopEndsEveryRobotAtTheSameStep) {
  PoseGraph graph = ReadG2o(testing::DataPath("sim5/graph.g2o"));
  const int d = graph.dim();
  auto s = testing::MakeTeam(std::move(graph), testing::InterleavedPartition(graph.num_poses(), 4));
  const Poses start = *ChordalInitialization(d, s->graph.num_poses(), s->graph.measurements());
  std::mt19937 rng(8);
  const Matrix X0 = testing::ToTeam(*s, LiftPoses(start, RandomLift(kRank, d, rng)));
  const RobotRtr runs = RunRobots(*s, X0, 4, /*stop_after=*/2);
  for (const RtrSummary& r : runs.summaries) {
    EXPECT_EQ(r.termination, RtrTerminationReason::kUserStopped) << r.BriefReport();
    EXPECT_EQ(r.iterations, 2);
    EXPECT_EQ(r.final_cost, runs.summaries[0].final_cost);
  }
}

}  // namespace
}  // namespace asapp
