// RobotDriver on a fake clock: robot 0 of data/tiny_2d.g2o (warm-started, so ready at once) driven by calling
// Advance at the times it returns, with a transport that counts publications and whose clock
// moves only when the test moves it (plus a fixed cost per read after an update, for the
// clock-less rules). Each schedule rule is checked against what it promises: the Poisson
// clock's count, a straggler's rate, periodic publications and status, the rate-0 idle rule and
// straggle, the time limit, the linger after convergence, the stop hook.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include "engine/agent_setup.h"
#include "asapp/engine/robot_driver.h"
#include "asapp/geometry/lifted.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/partition.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

constexpr double kNever = std::numeric_limits<double>::infinity();

/// A transport whose clock is `time`; after each Update the driver reads Now() once, and
/// `update_cost` is added at that read (how long the update "took"). Poll hands over `inbox`
/// once (a neighbour's separators).
class FakeClockTransport : public Transport {
 public:
  void PublishSeparators(const SeparatorMessage&) override { separator_times.push_back(time); }
  void PublishStatus(const StatusMessage&) override { status_times.push_back(time); }
  void Poll(MessageHandler& handler) override {
    for (const SeparatorMessage& m : inbox) handler.OnSeparators(m);
    inbox.clear();
  }
  double Now() const override {
    time += update_cost;
    return time;
  }
  mutable double time = 0.0;
  double update_cost = 0.0;
  std::vector<double> separator_times, status_times;
  std::vector<SeparatorMessage> inbox;
};

/// Catches what an agent publishes.
class CaptureTransport : public Transport {
 public:
  void PublishSeparators(const SeparatorMessage& m) override { separators.push_back(m); }
  void PublishStatus(const StatusMessage&) override {}
  void Poll(MessageHandler&) override {}
  double Now() const override { return 0.0; }
  std::vector<SeparatorMessage> separators;
};

/// Robot 0 of a team of `robots` on data/tiny_2d.g2o, warm-started at the file's estimate, so it
/// is ready at its first pass: alone (robots = 1), or with robot 1's separators waiting in its
/// inbox (robots = 2; robot 1 never moves).
struct Fixture {
  PoseGraph graph = ReadG2o(testing::DataPath("tiny_2d.g2o"));
  std::unique_ptr<Agent> agent, neighbour;
  FakeClockTransport transport;

  explicit Fixture(int robots = 1, double grad_tol = 0.0) {
    SolveOptions s;
    s.robots = robots;
    s.grad_tol = grad_tol;  // 0: never done
    const Partition partition = PartitionContiguous(graph.num_poses(), robots);
    std::mt19937 rng(1);
    const Matrix lift = RandomLift(s.rank, graph.dim(), rng);
    std::string error;
    for (int a = robots - 1; a >= 0; --a) {
      auto& slot = a == 0 ? agent : neighbour;
      slot = std::make_unique<Agent>(MakeRobotView(graph, partition, a), robots,
                                     MakeAgentOptions(s, kDefaultPreconditionedStep, /*warm_start=*/true), lift);
      EXPECT_TRUE(slot->Initialize(&graph.initial_estimate(), &error)) << error;
    }
    if (neighbour) {
      CaptureTransport capture;
      neighbour->PublishSeparators(capture, 0.0, 0);
      EXPECT_EQ(capture.separators.size(), 1u);
      transport.inbox = capture.separators;
    }
  }

  /// Advances the driver from t = 0 until `until` (or until it finishes); returns the passes.
  int Run(RobotDriver& driver, double until) {
    int passes = 0;
    transport.time = 0.0;
    while (!driver.finished() && transport.time < until) {
      const double wake = driver.Advance(transport.time);
      ++passes;
      if (wake == kNever) break;
      EXPECT_GE(wake, transport.time - 1e-12) << "a wake-up in the past";
      transport.time = std::max(wake, transport.time);
    }
    return passes;
  }
};

AgentLoopOptions TeamMode(double rate_hz) {
  AgentLoopOptions o;
  o.rate_hz = rate_hz;
  o.own_stop = false;
  o.seed = 7;
  return o;
}

TEST(RobotDriver, PoissonClockGivesRateTimesDuration) {
  Fixture a;
  AgentLoopOptions o = TeamMode(1000.0);
  RobotDriver driver(*a.agent, a.transport, o);
  a.Run(driver, 10.0);
  // Poisson(10,000): 4 standard deviations either side.
  EXPECT_NEAR(static_cast<double>(a.agent->updates()), 10000.0, 400.0);
  EXPECT_FALSE(driver.finished());
  ASSERT_TRUE(driver.result().ready_time.has_value());
  EXPECT_EQ(*driver.result().ready_time, 0.0);
}

TEST(RobotDriver, AStragglerRunsItsClockFTimesSlower) {
  Fixture a;
  AgentLoopOptions o = TeamMode(1000.0);
  o.straggle = 10.0;
  RobotDriver driver(*a.agent, a.transport, o);
  a.Run(driver, 10.0);
  EXPECT_NEAR(static_cast<double>(a.agent->updates()), 1000.0, 130.0);  // Poisson(1000), 4 sigma
}

TEST(RobotDriver, PublishesOnItsPeriodFromARandomPhaseAndStatusOnItsOwn) {
  Fixture a(/*robots=*/2);
  AgentLoopOptions o = TeamMode(1000.0);
  o.comm_period = 0.1;
  o.status_period = 0.02;
  RobotDriver driver(*a.agent, a.transport, o);
  a.Run(driver, 2.0);
  const std::vector<double>& t = a.transport.separator_times;
  ASSERT_GE(t.size(), 20u);
  EXPECT_EQ(t[0], 0.0);  // at once when ready
  EXPECT_GT(t[1], 0.0);
  EXPECT_LT(t[1], 0.1);  // then at a random phase
  for (std::size_t k = 2; k < t.size(); ++k) EXPECT_NEAR(t[k] - t[k - 1], 0.1, 1e-9) << "publication " << k;
  const std::vector<double>& s = a.transport.status_times;
  ASSERT_GE(s.size(), 99u);
  for (std::size_t k = 1; k < s.size(); ++k) EXPECT_NEAR(s[k] - s[k - 1], 0.02, 1e-9) << "status " << k;
}

TEST(RobotDriver, CommPeriodZeroPublishesAfterEveryUpdate) {
  Fixture a(/*robots=*/2);
  RobotDriver driver(*a.agent, a.transport, TeamMode(1000.0));
  a.Run(driver, 1.0);
  EXPECT_GT(a.agent->updates(), 800u);
  EXPECT_EQ(a.transport.separator_times.size(), a.agent->updates());
}

// Rate 0 with no news from neighbours (a team of one has none): every other pass waits
// idle_sleep before updating; a straggler then idles (F - 1) x each update's duration.
TEST(RobotDriver, RateZeroWaitsOnceOnUnchangedValuesAndAStragglerIdles) {
  for (const double straggle : {1.0, 4.0}) {
    SCOPED_TRACE("straggle " + std::to_string(straggle));
    Fixture a;
    a.transport.update_cost = 1e-4;
    AgentLoopOptions o = TeamMode(0.0);
    o.idle_sleep = 1e-4;
    o.straggle = straggle;
    RobotDriver driver(*a.agent, a.transport, o);
    a.Run(driver, 1.0);
    // One cycle: an update (cost 1e-4, idle (F - 1) 1e-4 after it), then a wait of 1e-4.
    const double cycle = 1e-4 * straggle + 1e-4;
    EXPECT_NEAR(static_cast<double>(a.agent->updates()), 1.0 / cycle, 0.02 / cycle);
  }
}

TEST(RobotDriver, ProcessModeEndsAtTheTimeLimit) {
  Fixture a;
  AgentLoopOptions o = TeamMode(100.0);
  o.own_stop = true;
  o.time_limit = 0.5;
  RobotDriver driver(*a.agent, a.transport, o);
  a.Run(driver, 10.0);
  ASSERT_TRUE(driver.finished());
  EXPECT_EQ(driver.result().termination, TerminationReason::kTimeLimit);
  EXPECT_GE(driver.result().end_time, 0.5);
  EXPECT_LT(driver.result().end_time, 0.5 + 0.03);  // the next wake-up after the limit (status 0.02)
  EXPECT_EQ(driver.Advance(11.0), kNever);
}

TEST(RobotDriver, ProcessModeLingersAfterConvergingThenStops) {
  Fixture a(/*robots=*/1, /*grad_tol=*/1e-3);
  AgentLoopOptions o = TeamMode(1000.0);
  o.own_stop = true;
  o.linger = 0.25;
  RobotDriver driver(*a.agent, a.transport, o);
  a.Run(driver, 30.0);
  ASSERT_TRUE(driver.finished());
  EXPECT_EQ(driver.result().termination, TerminationReason::kConverged);
  EXPECT_TRUE(a.agent->done());
  // It kept reporting its status while it lingered.
  const std::vector<double>& s = a.transport.status_times;
  ASSERT_GE(s.size(), 10u);
  EXPECT_GE(s.back(), driver.result().end_time - 0.25 - 1e-9);
  const std::uint64_t updates = a.agent->updates();
  EXPECT_LT(updates, 1000u) << "a team of one converges in a few hundred updates";
}

TEST(RobotDriver, TheStopHookEndsTheRun) {
  Fixture a;
  std::atomic<bool> stop{false};
  AgentLoopHooks hooks;
  hooks.stop = &stop;
  int calls = 0;
  hooks.each_iteration = [&](double now) {
    if (++calls == 50) stop.store(true);
    EXPECT_GE(now, 0.0);
  };
  RobotDriver driver(*a.agent, a.transport, TeamMode(1000.0), hooks);
  a.Run(driver, 10.0);
  ASSERT_TRUE(driver.finished());
  EXPECT_EQ(driver.result().termination, TerminationReason::kInterrupted);
  EXPECT_EQ(calls, 50);
}

}  // namespace
}  // namespace asapp
