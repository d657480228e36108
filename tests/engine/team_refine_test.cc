// The team refinement in rounds (--refine rtr on threads, engine/team_refine.h): it ends the run
// converged at the team's global gradnorm and at the certified optimum, counts its traffic, keeps
// the trace and honours Ctrl-C and the time limit; `auto` stays out of runs that study the
// asynchronous loop (a team of one refines too); sim and mpi refine when asked (sim in virtual
// time per round); lcm refuses `rtr`.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>

#include "asapp/engine/executors.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/solver/certifying_solver.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

constexpr double kGradTol = 1e-6;
constexpr double kOptimumRelTolerance = 1e-9;  // lifted cost against f*, at gradnorm 1e-6

SolveOptions RefineOptions() {
  SolveOptions o;
  o.executor = ExecutorKind::kThreads;
  o.robots = 5;
  o.refine = TeamRefine::kRtr;
  o.grad_tol = kGradTol;
  o.time_limit = 30.0;
  o.progress_period = 0.0;
  return o;
}

TEST(TeamRefine, ConvergesAtTheGlobalGradnormToTheCertifiedOptimum) {
  const PoseGraph graph = ReadG2o(testing::DataPath("sim5/graph.g2o"));
  const CertifySummary certified = SolveCertified(graph, CertifyOptions{});
  ASSERT_TRUE(certified.certified);
  const SolveResult r = SolveInProcess(graph, RefineOptions(), nullptr);
  ASSERT_EQ(TerminationName(r.termination), "converged") << r.message;
  EXPECT_EQ(r.refine.method, "rtr");
  EXPECT_EQ(r.refine.termination, "gradient_tolerance");
  EXPECT_LE(r.gradnorm, kGradTol) << "converged means the team's global gradnorm, not the local ones";
  EXPECT_NEAR(r.lifted_cost, certified.f_star, kOptimumRelTolerance * certified.f_star);
  EXPECT_NEAR(r.refine.lifted_cost, r.lifted_cost, 1e-9 * r.lifted_cost);
  EXPECT_GT(r.refine.tcg_iterations, 0);
  EXPECT_GE(r.refine.exchanges, static_cast<std::uint64_t>(r.refine.tcg_iterations));
  ASSERT_EQ(r.robots.size(), 5u);
  for (const RobotReport& robot : r.robots) EXPECT_GE(robot.messages_sent, r.refine.exchanges) << "one per neighbour per round";
  ASSERT_GE(r.trace.size(), 2u);
  for (std::size_t k = 1; k < r.trace.size(); ++k) EXPECT_GE(r.trace[k].time_s, r.trace[k - 1].time_s);
  EXPECT_LT(r.trace.back().gradnorm, r.trace.front().gradnorm);
  EXPECT_LT(r.cost, r.initial_lifted_cost);
}

TEST(TeamRefine, ATeamOfOneRefinesItsWholeGraphByDefault) {
  // One robot's block is the whole graph: the rounds are the centralized trust region (the
  // asynchronous loop alone, first-order steps, hit 20 s limits on five of the benchmark graphs).
  const PoseGraph graph = ReadG2o(testing::DataPath("tiny_3d.g2o"));
  const CertifySummary certified = SolveCertified(graph, CertifyOptions{});
  ASSERT_TRUE(certified.certified);
  SolveOptions o = RefineOptions();
  o.robots = 1;
  o.refine = TeamRefine::kAuto;
  const SolveResult r = SolveInProcess(graph, o, nullptr);
  ASSERT_EQ(TerminationName(r.termination), "converged") << r.message;
  EXPECT_EQ(r.refine.method, "rtr");
  EXPECT_LE(r.gradnorm, kGradTol);
  EXPECT_NEAR(r.lifted_cost, certified.f_star, kOptimumRelTolerance * certified.f_star);
  ASSERT_EQ(r.robots.size(), 1u);
  EXPECT_EQ(r.robots[0].messages_sent, 0u) << "nobody to send to";
}

TEST(TeamRefine, ACtrlCBeforeTheFirstRoundStillWritesTheStart) {
  const PoseGraph graph = ReadG2o(testing::DataPath("sim5/graph.g2o"));
  std::atomic<bool> interrupted{true};
  const SolveResult r = SolveInProcess(graph, RefineOptions(), nullptr, {}, &interrupted);
  EXPECT_EQ(TerminationName(r.termination), "interrupted");
  EXPECT_EQ(r.poses.size(), graph.num_poses());
  EXPECT_TRUE(std::isfinite(r.cost));
}

TEST(TeamRefine, ATimeLimitInsideTheFirstStepEndsWithTheStart) {
  const PoseGraph graph = ReadG2o(testing::DataPath("sim5/graph.g2o"));
  SolveOptions o = RefineOptions();
  o.time_limit = 1e-6;
  const SolveResult r = SolveInProcess(graph, o, nullptr);
  EXPECT_EQ(TerminationName(r.termination), "time_limit");
  EXPECT_EQ(r.poses.size(), graph.num_poses());
  EXPECT_TRUE(std::isfinite(r.cost));
  EXPECT_LE(r.lifted_cost, r.initial_lifted_cost * (1.0 + 1e-12));
}

TEST(TeamRefine, AutoRefinesOnlyRunsThatDoNotStudyTheAsynchronousLoop) {
  SolveOptions o;
  o.executor = ExecutorKind::kThreads;
  EXPECT_TRUE(o.RefineInRounds());
  for (auto change : std::vector<void (*)(SolveOptions&)>{
           [](SolveOptions& s) { s.latency = 0.01; }, [](SolveOptions& s) { s.drop_rate = 0.1; },
           [](SolveOptions& s) { s.comm_period = 0.1; }, [](SolveOptions& s) { s.rate_hz = 100.0; },
           [](SolveOptions& s) { s.straggle_robot = 1; }, [](SolveOptions& s) { s.refine = TeamRefine::kNone; }}) {
    SolveOptions c = o;
    change(c);
    EXPECT_FALSE(c.RefineInRounds()) << c;
  }
  {
    SolveOptions c = o;
    c.robots = 1;
    EXPECT_TRUE(c.RefineInRounds()) << "a team of one refines too (its block is the whole graph)";
  }
  {
    SolveOptions c = o;
    c.executor = ExecutorKind::kSim;
    EXPECT_FALSE(c.RefineInRounds()) << "auto never refines in sim (the paper's loop)";
    c.executor = ExecutorKind::kLcm;
    EXPECT_TRUE(c.RefineInRounds()) << "auto refines on lcm over its lossy link";
    c.drop_rate = 0.1;
    EXPECT_FALSE(c.RefineInRounds()) << "not when the user studies a lossy network";
  }
  {
    SolveOptions c = o;
    c.executor = ExecutorKind::kMpi;
    EXPECT_TRUE(c.RefineInRounds()) << "auto refines on mpi as on threads";
    c.latency = 0.01;
    EXPECT_FALSE(c.RefineInRounds());
  }
  {
    SolveOptions c = o;
    c.executor = ExecutorKind::kLcm;
    c.refine = TeamRefine::kRtr;
    std::string error;
    EXPECT_TRUE(c.IsValid(&error)) << error;
    EXPECT_TRUE(c.RefineInRounds()) << "lcm refines when asked (tests/transport/lcm_refine_test.cc)";
  }
  {
    SolveOptions c = o;
    c.executor = ExecutorKind::kMpi;
    c.refine = TeamRefine::kRtr;
    std::string error;
    EXPECT_TRUE(c.IsValid(&error)) << error;
    EXPECT_TRUE(c.RefineInRounds()) << "mpi refines when asked (tests/mpi/mpi_refine_test.cc)";
  }
  SolveOptions sim = o;
  sim.executor = ExecutorKind::kSim;
  sim.refine = TeamRefine::kRtr;
  std::string error;
  EXPECT_TRUE(sim.IsValid(&error)) << error;
  EXPECT_TRUE(sim.RefineInRounds());
}

TEST(TeamRefine, InSimEveryRoundCostsOneUpdatePeriodPlusTheLatencyOfVirtualTime) {
  const PoseGraph graph = ReadG2o(testing::DataPath("sim5/graph.g2o"));
  const CertifySummary certified = SolveCertified(graph, CertifyOptions{});
  ASSERT_TRUE(certified.certified);
  SolveOptions o = RefineOptions();
  o.executor = ExecutorKind::kSim;
  o.rate_hz = 500.0;
  o.latency = 0.003;
  const SolveResult r = SolveInProcess(graph, o, nullptr);
  ASSERT_EQ(TerminationName(r.termination), "converged") << r.message;
  EXPECT_EQ(r.refine.method, "rtr");
  EXPECT_NEAR(r.lifted_cost, certified.f_star, kOptimumRelTolerance * certified.f_star);
  // Virtual time: (1/500 + 0.003) s per exchange, the closing exchange included.
  const double round = 1.0 / 500.0 + 0.003;
  EXPECT_NEAR(r.refine.seconds, round * static_cast<double>(r.refine.exchanges), 1e-9);
  EXPECT_NEAR(r.seconds_optimize, round * static_cast<double>(r.refine.exchanges + 1), 1e-9);
  ASSERT_GE(r.trace.size(), 2u);
  for (std::size_t k = 1; k < r.trace.size(); ++k) EXPECT_GE(r.trace[k].time_s, r.trace[k - 1].time_s);
  // Deterministic: a second run takes the same rounds to the same cost.
  const SolveResult again = SolveInProcess(graph, o, nullptr);
  EXPECT_EQ(again.refine.exchanges, r.refine.exchanges);
  EXPECT_EQ(again.lifted_cost, r.lifted_cost);
  // A virtual time limit inside the rounds stops them there.
  o.time_limit = round * 20.0;
  const SolveResult cut = SolveInProcess(graph, o, nullptr);
  EXPECT_EQ(TerminationName(cut.termination), "time_limit");
  EXPECT_LE(cut.seconds_optimize, o.time_limit + 1e-12);
  EXPECT_LT(cut.refine.exchanges, r.refine.exchanges);
}

}  // namespace
}  // namespace asapp
