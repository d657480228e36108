// Synchronous baselines (SolveSynchronous): the round clock, the update counts of each schedule,
// determinism, and RBCD's monotone decrease of the cost (exact block steps, one robot at a time).
#include <gtest/gtest.h>

#include <cmath>

#include "asapp/engine/sync_executors.h"
#include "asapp/graph/g2o_io.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

const PoseGraph& Sim3() {
  static const PoseGraph g = ReadG2o(testing::DataPath("sim3_small/graph.g2o"));
  return g;
}

SolveOptions Base() {
  SolveOptions o;
  o.robots = 3;
  o.rate_hz = 100.0;
  o.comm_period = 0.05;
  o.step = 0.2;
  o.time_limit = 2.0;
  o.grad_tol = 0.0;
  o.trace_period = 0.1;
  return o;
}

TEST(SyncExecutors, RoundClockAndDefaults) {
  SolveOptions o = Base();
  SyncOptions s;
  EXPECT_DOUBLE_EQ(SyncRoundSeconds(s, o), 0.05);  // the comm-period bounds the round
  EXPECT_EQ(SyncUpdatesPerRound(s, o), 5);         // 100 Hz for 0.05 s
  o.comm_period = 0.0;
  o.latency = 0.01;
  EXPECT_DOUBLE_EQ(SyncRoundSeconds(s, o), 0.02);  // one update plus the latency
  EXPECT_EQ(SyncUpdatesPerRound(s, o), 1);
  s.round_seconds = 0.3;
  s.updates_per_round = 2;
  EXPECT_DOUBLE_EQ(SyncRoundSeconds(s, o), 0.3);
  EXPECT_EQ(SyncUpdatesPerRound(s, o), 2);
  EXPECT_EQ(ParseSyncScheme("rbcd"), SyncScheme::kRbcd);
  EXPECT_FALSE(ParseSyncScheme("gauss-seidel"));
}

TEST(SyncExecutors, JacobiCountsUpdatesAndIsDeterministic) {
  const SolveOptions o = Base();
  const SolveResult a = SolveSynchronous(Sim3(), o, SyncOptions{}, nullptr);
  const SolveResult b = SolveSynchronous(Sim3(), o, SyncOptions{}, nullptr);
  ASSERT_EQ(a.termination, TerminationReason::kTimeLimit) << a.message;
  EXPECT_EQ(a.executor, "jacobi");
  // 2 s / 0.05 s = 40 rounds, every robot 5 updates per round.
  EXPECT_EQ(a.total_updates, 40u * 3u * 5u);
  for (const RobotReport& r : a.robots) EXPECT_EQ(r.updates, 200u);
  EXPECT_NEAR(a.seconds_optimize, 2.0, 1e-9);
  EXPECT_NEAR(a.trace.back().time_s, 2.0, 1e-9);
  ASSERT_EQ(a.trace.size(), b.trace.size());
  for (std::size_t k = 0; k < a.trace.size(); ++k) {
    EXPECT_EQ(a.trace[k].lifted_cost, b.trace[k].lifted_cost);
    const double rounds = a.trace[k].time_s / 0.05;
    EXPECT_NEAR(rounds, std::round(rounds), 1e-9) << "samples fall on round boundaries";
  }
  EXPECT_LT(a.lifted_cost, a.initial_lifted_cost);
  EXPECT_LT(a.gradnorm, 0.01 * a.initial_gradnorm) << a.gradnorm << " vs " << a.initial_gradnorm;
}

TEST(SyncExecutors, RbcdUpdatesOneRobotPerRoundAndNeverRaisesTheCost) {
  SolveOptions o = Base();
  o.local_solver = LocalSolver::kTrustRegion;
  o.step.reset();
  SyncOptions s{SyncScheme::kRbcd, 0.0, 1};
  const SolveResult r = SolveSynchronous(Sim3(), o, s, nullptr);
  ASSERT_EQ(r.termination, TerminationReason::kTimeLimit) << r.message;
  EXPECT_EQ(r.executor, "rbcd");
  EXPECT_EQ(r.total_updates, 40u);  // one update per round
  for (const RobotReport& rep : r.robots) EXPECT_GE(rep.updates, 13u);
  for (std::size_t k = 1; k < r.trace.size(); ++k)
    EXPECT_LE(r.trace[k].lifted_cost, r.trace[k - 1].lifted_cost * (1 + 1e-12)) << "sample " << k;
  EXPECT_LT(r.lifted_cost, r.initial_lifted_cost);
  EXPECT_LT(r.gradnorm, 0.01 * r.initial_gradnorm) << r.gradnorm << " vs " << r.initial_gradnorm;
}

}  // namespace
}  // namespace asapp
