// The `threads` executor (real clocks, one thread per robot): it converges to the same optimum as
// the simulation, runs with --rate 0, and a Ctrl-C (SIGINT), SIGTERM or SIGHUP ends `asapp solve`
// with exit code 130 after writing a valid solution. These tests use wall time by nature; every wait is bounded.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "asapp/engine/executors.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/problem/evaluation.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

using testing::ReadText;

constexpr double kThreadsTimeLimitS = 4.0;      // wall-clock cap of the convergence run
constexpr double kThreadsGradTol = 1e-4;
constexpr double kGradnormBound = 1e-3;
constexpr double kCostAgreement = 1e-7;         // relative, threads against sim lifted cost
constexpr double kInterruptAfterS = 1.5;
constexpr double kChildDeadlineS = 60.0;        // kill the child and fail after this
constexpr int kExitInterrupted = 130;

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

SolveOptions Sim3Options(ExecutorKind executor) {
  SolveOptions o;
  o.executor = executor;
  o.robots = 3;
  o.grad_tol = kThreadsGradTol;
  o.time_limit = executor == ExecutorKind::kSim ? 100.0 : kThreadsTimeLimitS;
  o.progress_period = 0.0;
  o.seed = 5;
  o.refine = TeamRefine::kNone;  // the asynchronous loop is what these tests are about
  return o;
}

TEST(ThreadsExecutor, ConvergesToTheSimulatedResult) {
  const PoseGraph graph = ReadG2o(testing::DataPath("sim3_small/graph.g2o"));
  const SolveResult sim = SolveInProcess(graph, Sim3Options(ExecutorKind::kSim), nullptr);
  ASSERT_EQ(TerminationName(sim.termination), "converged") << sim.message;
  const SolveResult threads = SolveInProcess(graph, Sim3Options(ExecutorKind::kThreads), nullptr);
  ::testing::Test::RecordProperty("threads_seconds", std::to_string(threads.seconds_optimize));
  ::testing::Test::RecordProperty("threads_updates", std::to_string(threads.total_updates));
  EXPECT_EQ(TerminationName(threads.termination), "converged") << threads.message;
  EXPECT_EQ(threads.executor, "threads");
  EXPECT_LT(threads.gradnorm, kGradnormBound);
  EXPECT_NEAR(threads.lifted_cost, sim.lifted_cost, kCostAgreement * sim.lifted_cost);
  EXPECT_NEAR(threads.cost, sim.cost, kCostAgreement * sim.cost);
  ASSERT_EQ(threads.robots.size(), 3u);
  for (const RobotReport& r : threads.robots) {
    EXPECT_GT(r.updates, 0u);
    EXPECT_GT(r.messages_received, 0u);
    EXPECT_GT(r.staleness_s_p99, 0.0) << "on real clocks a copy is older than zero when used";
    EXPECT_LT(r.staleness_s_p99, kThreadsTimeLimitS);
  }
  // The trace follows the run: times in order within the run, and the team got better.
  ASSERT_GE(threads.trace.size(), 2u);
  for (std::size_t k = 1; k < threads.trace.size(); ++k)
    EXPECT_GE(threads.trace[k].time_s, threads.trace[k - 1].time_s) << "sample " << k;
  EXPECT_GT(threads.trace.back().time_s, threads.trace.front().time_s);
  EXPECT_LE(threads.trace.back().time_s, threads.seconds_optimize + 0.1);
  EXPECT_LT(threads.trace.back().gradnorm, threads.trace.front().gradnorm);
}

// --drop-rate on the in-process executors: a robot loses 30% of what it receives (sim: of the
// deliveries; threads: through the fault-injecting decorator), the team still converges to the
// loss-free optimum, and in sim the share of messages that arrive per message sent falls.
TEST(ThreadsExecutor, ConvergesUnderMessageLoss) {
  constexpr double kDrop = 0.3;
  const PoseGraph graph = ReadG2o(testing::DataPath("sim3_small/graph.g2o"));
  const SolveResult clean = SolveInProcess(graph, Sim3Options(ExecutorKind::kSim), nullptr);
  ASSERT_EQ(TerminationName(clean.termination), "converged") << clean.message;
  auto arrival_share = [](const SolveResult& r) {
    double sent = 0.0, received = 0.0;
    for (const RobotReport& robot : r.robots) {
      sent += static_cast<double>(robot.messages_sent);
      received += static_cast<double>(robot.messages_received);
    }
    return received / sent;
  };
  for (const ExecutorKind executor : {ExecutorKind::kSim, ExecutorKind::kThreads}) {
    SCOPED_TRACE(ExecutorName(executor));
    SolveOptions o = Sim3Options(executor);
    o.drop_rate = kDrop;
    const SolveResult lossy = SolveInProcess(graph, o, nullptr);
    EXPECT_EQ(TerminationName(lossy.termination), "converged") << lossy.message;
    EXPECT_LT(lossy.gradnorm, kGradnormBound);
    EXPECT_NEAR(lossy.lifted_cost, clean.lifted_cost, kCostAgreement * clean.lifted_cost);
    if (executor == ExecutorKind::kSim) {
      // Below 1 - kDrop exactly would need the same mix of statuses and separators in both runs,
      // and the initialisation rounds (counted too) are loss-free: measured 0.79.
      const double ratio = arrival_share(lossy) / arrival_share(clean);
      EXPECT_GT(ratio, 1.0 - kDrop - 0.1) << "arrivals per message sent, lossy against clean";
      EXPECT_LT(ratio, 0.85) << "arrivals per message sent, lossy against clean";
    }
  }
}

TEST(ThreadsExecutor, RunsAsFastAsPossibleWithRateZero) {
  const std::string out = testing::TempDir() + "/out";
  const testing::CommandResult r =
      // --refine none: this is the asynchronous loop's test; with grad-tol 0 the team refinement
      // could take the whole time limit on a loaded machine (0 updates, seen in CI).
      testing::RunCli({"solve", testing::DataPath("sim3_small/graph.g2o"), "--robots", "3", "--rate", "0",
                       "--refine", "none", "--time-limit", "1", "--grad-tol", "0", "--out", out, "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = nlohmann::json::parse(ReadText(out + "/summary.json"));
  EXPECT_EQ(s["termination"], "time_limit");
  EXPECT_GT(s["rate_hz"].get<double>(), 0.0);
  EXPECT_GT(s["step_inputs"]["rate_hz"].get<double>(), 0.0) << "the step must use a measured rate, not 0";
  EXPECT_GT(s["step"].get<double>(), 0.0);
  EXPECT_TRUE(s["lifted_cost"].is_number());
  for (const auto& robot : s["robots"]) EXPECT_GT(robot["updates"].get<long>(), 0);
}

/// Starts `asapp ARGS` with stdout and stderr going to files; returns the pid.
pid_t Spawn(const std::vector<std::string>& args, const std::string& out_file, const std::string& err_file) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::vector<std::string> all{testing::CliPath()};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (!std::freopen(out_file.c_str(), "w", stdout) || !std::freopen(err_file.c_str(), "w", stderr)) _exit(127);
    ::execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

/// Every stop signal (docs/INTERFACES.md "Exit codes") ends the run the same way.
class StopSignal : public ::testing::TestWithParam<int> {};

TEST_P(StopSignal, WritesTheCurrentSolutionAndExits130) {
  const int stop_signal = GetParam();
  const std::string dir = testing::TempDir();
  const std::string out = dir + "/out", err_file = dir + "/stderr.txt";
  const std::string graph_path = testing::DataPath("sim5/graph.g2o");
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = Spawn({"solve", graph_path, "--robots", "5", "--time-limit", "60", "--grad-tol", "0", "--out", out},
                          dir + "/stdout.txt", err_file);
  ASSERT_GT(pid, 0);
  // Interrupt once the solve is optimising (its first progress line is printed after the signal
  // handlers are installed) and at least kInterruptAfterS after the start.
  bool optimising = false;
  while (Seconds(start) < kChildDeadlineS) {
    optimising = ReadText(err_file).find("[asapp] t=") != std::string::npos;
    if (optimising && Seconds(start) >= kInterruptAfterS) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(optimising) << "no progress line within " << kChildDeadlineS << " s: " << ReadText(err_file);
  ::kill(pid, stop_signal);
  const auto interrupted_at = std::chrono::steady_clock::now();
  int status = 0;
  pid_t done = 0;
  while ((done = ::waitpid(pid, &status, WNOHANG)) == 0 && Seconds(start) < kChildDeadlineS + 10.0)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  if (done == 0) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
    FAIL() << "asapp solve did not stop after signal " << stop_signal;
  }
  const double stop_latency = Seconds(interrupted_at);
  ::testing::Test::RecordProperty("seconds_from_sigint_to_exit", std::to_string(stop_latency));
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  EXPECT_EQ(WEXITSTATUS(status), kExitInterrupted) << ReadText(err_file);
  EXPECT_LT(stop_latency, 10.0) << "signal " << stop_signal << " took long to take effect";

  const PoseGraph graph = ReadG2o(graph_path);
  const Poses solution = ReadG2oEstimate(out + "/solution.g2o", graph);
  ASSERT_EQ(solution.size(), graph.num_poses());
  const nlohmann::json s = nlohmann::json::parse(ReadText(out + "/summary.json"));
  EXPECT_EQ(s["termination"], "interrupted");
  EXPECT_LT(s["seconds"]["optimize"].get<double>(), 60.0);
  EXPECT_NEAR(MleCost(graph, solution), s["cost"].get<double>(), 1e-9 * s["cost"].get<double>());
  EXPECT_LT(s["lifted_cost"].get<double>(), s["initial_lifted_cost"].get<double>()) << "it did optimise";
}

INSTANTIATE_TEST_SUITE_P(ThreadsExecutor, StopSignal, ::testing::Values(SIGINT, SIGTERM, SIGHUP),
                         [](const ::testing::TestParamInfo<int>& info) {
                           if (info.param == SIGINT) return std::string("SIGINT");
                           return std::string(info.param == SIGTERM ? "SIGTERM" : "SIGHUP");
                         });

}  // namespace
}  // namespace asapp
