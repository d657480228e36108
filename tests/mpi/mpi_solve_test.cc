// `mpiexec -n N asapp solve ... --transport mpi` end to end: convergence of the asynchronous loop
// (--refine none) to the sim executor's optimum (and the certified f*) on 2, 3 and 5 ranks
// oversubscribed on 2 cores, summary.json
// with the in-process keys, per-robot graph files, the straggler ratio, --comm-period/--latency,
// ranks != robots, a missing file on one rank, Ctrl-C, and --robust gnc-tls rejecting planted
// outliers on 3 ranks. Every run has a deadline.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "testing/test_util.h"
#include "asapp/engine/executors.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/robot_graph.h"
#include "asapp/problem/evaluation.h"
#include "asapp/solver/certifying_solver.h"
#include "mpi_test_util.h"
#include "testing/robust_test_util.h"

namespace asapp {
namespace {

using testing::ReadText;

constexpr double kGradTol = 1e-4;          // distributed stop, as the threads executor's test
constexpr double kTimeLimitS = 40.0;       // wall cap of one convergence run
constexpr double kGradnormBound = 2e-3;    // global gradnorm at the end
constexpr double kCostAgreement = 1e-6;    // relative, mpi against sim
constexpr double kGapBound = 1e-5;         // relative optimality gap against the certified f*
constexpr double kStraggleFactor = 10.0;
constexpr double kStraggleRatio = 5.0;     // others must do >= this many times the straggler's updates
constexpr double kInterruptAfterS = 2.0;
constexpr double kDeadlineS = 150.0;

nlohmann::json Summary(const std::string& out) { return nlohmann::json::parse(ReadText(out + "/summary.json")); }

/// Key paths of a summary (arrays by their first element), to compare executors' schemas.
void Keys(const nlohmann::json& j, const std::string& prefix, std::set<std::string>* out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      out->insert(prefix + it.key());
      Keys(it.value(), prefix + it.key() + ".", out);
    }
  } else if (j.is_array() && !j.empty()) {
    Keys(j.front(), prefix + "[].", out);
  }
}

/// A team graph of `robots` x 20 poses (symbol keys), made by `asapp simulate`.
std::string SimulatedGraph(int robots, const std::string& tmp) {
  const std::string dir = tmp + "/sim" + std::to_string(robots);
  const testing::CommandResult r = testing::RunCli({"simulate", "--robots", std::to_string(robots), "--poses-per-robot",
                                                    "20", "--seed", "11", "--out", dir, "--quiet"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return dir + "/graph.g2o";
}

struct Reference {
  double f_star = 0.0;
  SolveResult sim;
};

Reference ReferenceFor(const std::string& path, int robots) {
  const PoseGraph graph = ReadG2o(path);
  Reference ref;
  const CertifySummary c = SolveCertified(graph, CertifyOptions{});
  EXPECT_TRUE(c.certified);
  ref.f_star = c.f_star;
  SolveOptions o;
  o.executor = ExecutorKind::kSim;
  o.robots = robots;
  o.grad_tol = kGradTol;
  o.time_limit = 200.0;
  o.progress_period = 0.0;
  ref.sim = SolveInProcess(graph, o, nullptr);
  EXPECT_EQ(TerminationName(ref.sim.termination), "converged") << ref.sim.message;
  return ref;
}

std::vector<std::string> SolveArgs(const std::string& graph, int robots, const std::string& out) {
  return {"solve", graph, "--transport", "mpi", "--robots", std::to_string(robots), "--grad-tol",
          std::to_string(kGradTol), "--time-limit", std::to_string(kTimeLimitS), "--out", out, "--quiet"};
}

void ExpectConverged(const nlohmann::json& s, const Reference& ref, int robots) {
  EXPECT_EQ(s["executor"], "mpi");
  EXPECT_EQ(s["termination"], "converged") << s.dump(1);
  EXPECT_LT(s["gradnorm"].get<double>(), kGradnormBound);
  EXPECT_NEAR(s["cost"].get<double>(), ref.sim.cost, kCostAgreement * ref.sim.cost);
  EXPECT_NEAR(s["lifted_cost"].get<double>(), ref.sim.lifted_cost, kCostAgreement * ref.sim.lifted_cost);
  EXPECT_LT(s["optimality_gap"].get<double>(), kGapBound * ref.f_star);
  ASSERT_EQ(s["robots"].size(), static_cast<std::size_t>(robots));
  const double rounds = s["refine"]["tcg_iterations"].get<double>();  // 0 without the rounds
  for (const auto& r : s["robots"]) {
    EXPECT_GT(r["updates"].get<double>() + rounds, 0) << "asynchronous updates or rounds";
    EXPECT_GT(r["messages_received"].get<double>(), 0);
  }
}

class MpiSolveConverges : public ::testing::TestWithParam<int> {};

TEST_P(MpiSolveConverges, ToTheSimOptimum) {
  ASAPP_MPI_OR_SKIP();
  const int robots = GetParam();
  const std::string tmp = testing::TempDir();
  const std::string graph = robots == 3 ? testing::DataPath("sim3_small/graph.g2o") : SimulatedGraph(robots, tmp);
  const Reference ref = ReferenceFor(graph, robots);
  const std::string out = tmp + "/mpi" + std::to_string(robots);
  std::vector<std::string> args = SolveArgs(graph, robots, out);
  // The asynchronous loop itself (the paper's algorithm) against sim: no rounds (--refine auto
  // would refine on mpi; tests/mpi/mpi_refine_test.cc has those).
  args.insert(args.end(), {"--f-star", std::to_string(ref.f_star), "--refine", "none"});
  const auto start = std::chrono::steady_clock::now();
  const testing::CommandResult r = testing::RunMpi(robots, args, kDeadlineS);
  ::testing::Test::RecordProperty(
      "wall_s", std::to_string(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = Summary(out);
  ExpectConverged(s, ref, robots);
  EXPECT_TRUE(std::filesystem::exists(out + "/solution.g2o"));
  EXPECT_TRUE(std::filesystem::exists(out + "/trace.csv"));
  for (int k = 0; k < robots; ++k) EXPECT_TRUE(std::filesystem::exists(out + "/robot_" + std::to_string(k) + ".tum"));
  ::testing::Test::RecordProperty("seconds_optimize", std::to_string(s["seconds"]["optimize"].get<double>()));
}

INSTANTIATE_TEST_SUITE_P(Ranks, MpiSolveConverges, ::testing::Values(2, 3, 5));

// --drop-rate on MPI: every rank loses 30% of what it reads (a fault injector in front of its
// windows); the team still converges to the centralized optimum.
TEST(MpiSolve, ConvergesUnderMessageLoss) {
  ASAPP_MPI_OR_SKIP();
  const std::string graph = testing::DataPath("sim3_small/graph.g2o");
  const Reference ref = ReferenceFor(graph, 3);
  const std::string out = testing::TempDir() + "/lossy";
  std::vector<std::string> args = SolveArgs(graph, 3, out);
  args.insert(args.end(), {"--f-star", std::to_string(ref.f_star), "--drop-rate", "0.3"});
  const testing::CommandResult r = testing::RunMpi(3, args, kDeadlineS);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = Summary(out);
  ExpectConverged(s, ref, 3);
}

TEST(MpiSolve, SummaryHasTheInProcessKeys) {
  ASAPP_MPI_OR_SKIP();
  const std::string graph = testing::DataPath("sim3_small/graph.g2o");
  const std::string dir = testing::TempDir();
  const testing::CommandResult threads = testing::RunCli(
      {"solve", graph, "--robots", "3", "--time-limit", "1", "--out", dir + "/threads", "--quiet"});
  ASSERT_EQ(threads.exit_code, 0) << threads.err;
  const testing::CommandResult mpi =
      testing::RunMpi(3, {"solve", graph, "--transport", "mpi", "--robots", "3", "--time-limit", "5", "--out",
                          dir + "/mpi", "--quiet"},
                      kDeadlineS);
  ASSERT_EQ(mpi.exit_code, 0) << mpi.err;
  std::set<std::string> a, b;
  Keys(Summary(dir + "/threads"), "", &a);
  Keys(Summary(dir + "/mpi"), "", &b);
  EXPECT_EQ(a, b);
  EXPECT_EQ(Summary(dir + "/mpi")["executor"], "mpi");
}

TEST(MpiSolve, PerRobotGraphFilesConvergeToTheSameOptimum) {
  ASAPP_MPI_OR_SKIP();
  const std::string path = testing::DataPath("sim3_small/graph.g2o");
  const PoseGraph graph = ReadG2o(path);
  const Partition partition = PartitionByRobotLetters(graph, 3);
  const std::string dir = testing::TempDir();
  for (int k = 0; k < 3; ++k) WriteG2o(dir + "/robot_" + std::to_string(k) + ".g2o", ExtractRobotGraph(graph, partition, k));
  const Reference ref = ReferenceFor(path, 3);
  std::vector<std::string> args = SolveArgs(path, 3, dir + "/out");
  args.insert(args.end(), {"--robot-graph", dir + "/robot_{robot}.g2o", "--f-star", std::to_string(ref.f_star)});
  const testing::CommandResult r = testing::RunMpi(3, args, kDeadlineS);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ExpectConverged(Summary(dir + "/out"), ref, 3);
}

TEST(MpiSolve, MissingRobotGraphOnOneRankFailsEveryRankCleanly) {
  ASAPP_MPI_OR_SKIP();
  const std::string path = testing::DataPath("sim3_small/graph.g2o");
  const PoseGraph graph = ReadG2o(path);
  const Partition partition = PartitionByRobotLetters(graph, 3);
  const std::string dir = testing::TempDir();
  for (int k = 0; k < 2; ++k) WriteG2o(dir + "/robot_" + std::to_string(k) + ".g2o", ExtractRobotGraph(graph, partition, k));
  std::vector<std::string> args = SolveArgs(path, 3, dir + "/out");
  args.insert(args.end(), {"--robot-graph", dir + "/robot_{robot}.g2o"});
  const testing::CommandResult r = testing::RunMpi(3, args, 60.0);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("rank 2"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("robot_2.g2o"), std::string::npos) << r.err;
}

TEST(MpiSolve, RanksDifferentFromRobotsIsBadUsage) {
  ASAPP_MPI_OR_SKIP();
  const testing::CommandResult r = testing::RunMpi(
      2, {"solve", testing::DataPath("sim3_small/graph.g2o"), "--transport", "mpi", "--robots", "3", "--quiet"}, 60.0);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("ranks"), std::string::npos) << r.err;
}

// --straggle 1:10 runs robot 1's Poisson clock at a tenth of the others' rate. A synchronous
// scheme would give every robot the same count; here the others must complete kStraggleRatio
// times as many. The rate is low enough that no robot needs much CPU, so the ratio does not hang
// on the scheduler; the run is still repeated up to kStraggleTries times and the best ratio
// counts (a synchronous scheme fails every try).
TEST(MpiSolve, AStragglerDoesNotSlowTheOthers) {
  ASAPP_MPI_OR_SKIP();
  constexpr int kStraggleTries = 5;
  const std::string tmp = testing::TempDir();
  const testing::CommandResult sim = testing::RunCli(
      {"simulate", "--robots", "3", "--poses-per-robot", "100", "--seed", "11", "--out", tmp + "/graph", "--quiet"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  double best = 0.0;
  std::string all;
  for (int attempt = 0; attempt < kStraggleTries && best < kStraggleRatio; ++attempt) {
    const std::string out = tmp + "/out" + std::to_string(attempt);
    const testing::CommandResult r = testing::RunMpi(
        3, {"solve", tmp + "/graph/graph.g2o", "--transport", "mpi", "--robots", "3", "--rate", "200", "--init", "spanning-tree", "--straggle",
            "1:" + std::to_string(kStraggleFactor), "--grad-tol", "1e-12", "--time-limit", "3", "--trace-period", "1",
            "--out", out, "--quiet"},
        kDeadlineS);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const nlohmann::json s = Summary(out);
    const double straggler = s["robots"][1]["updates"].get<double>();
    ASSERT_GT(straggler, 0);
    const double ratio = std::min(s["robots"][0]["updates"].get<double>(), s["robots"][2]["updates"].get<double>()) / straggler;
    best = std::max(best, ratio);
    all += s["robots"].dump() + "\n";
    ::testing::Test::RecordProperty("ratio_" + std::to_string(attempt), std::to_string(ratio));
  }
  EXPECT_GE(best, kStraggleRatio) << "the others did not outpace the straggler:\n" << all;
}

TEST(MpiSolve, CommPeriodAndLatencyDelayTheCopies) {
  ASAPP_MPI_OR_SKIP();
  constexpr double kLatency = 0.02;
  const std::string out = testing::TempDir() + "/out";
  const testing::CommandResult r = testing::RunMpi(
      3, {"solve", testing::DataPath("sim3_small/graph.g2o"), "--transport", "mpi", "--robots", "3", "--rate", "200",
          "--comm-period", "0.01", "--latency", std::to_string(kLatency), "--time-limit", "3", "--out", out, "--quiet"},
      kDeadlineS);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = Summary(out);
  EXPECT_DOUBLE_EQ(s["options"]["latency"].get<double>(), kLatency);
  for (const auto& robot : s["robots"]) {
    EXPECT_GT(robot["updates"].get<double>(), 0);
    // Every copy a robot used was the latency old when used, up to the ranks' clock offsets (each
    // starts its clock at its own exit from a barrier: a few ms apart on a loaded machine; CI
    // measured a median of 0.0165 s for 0.02 with five ranks spinning at rate 0).
    EXPECT_GE(robot["staleness_s"]["median"].get<double>(), 0.75 * kLatency) << robot.dump();
  }
  EXPECT_LT(s["gradnorm"].get<double>(), s["initial_gradnorm"].get<double>());
}

void ExpectInterruptedSolution(const std::string& out, const testing::CommandResult& r) {
  ASSERT_TRUE(std::filesystem::exists(out + "/summary.json")) << r.err;
  const nlohmann::json s = Summary(out);
  EXPECT_EQ(s["termination"], "interrupted");
  const PoseGraph graph = ReadG2o(testing::DataPath("sim3_small/graph.g2o"));
  EXPECT_EQ(ReadG2oEstimate(out + "/solution.g2o", graph).size(), graph.num_poses());
  // Work was done before the stop: asynchronous updates, or rounds of the refinement.
  const double rounds = s["refine"]["tcg_iterations"].get<double>();
  for (const auto& robot : s["robots"]) EXPECT_GT(robot["updates"].get<double>() + rounds, 0);
}

std::vector<std::string> LongRun(const std::string& out) {
  return {"solve", testing::DataPath("sim3_small/graph.g2o"), "--transport", "mpi", "--robots", "3", "--grad-tol",
          "1e-12", "--time-limit", "60", "--out", out, "--quiet"};
}

// Ctrl-C reaches mpiexec, which (Open MPI) sends SIGTERM to every rank and SIGKILL 1 s later, and
// exits 1 whatever the ranks return; the ranks must stop and rank 0 write the solution in time.
TEST(MpiSolve, CtrlCOnMpiexecStopsEveryRankAndWritesTheSolution) {
  ASAPP_MPI_OR_SKIP();
  const std::string out = testing::TempDir() + "/out";
  const testing::MpiJob job = testing::SpawnMpi(3, LongRun(out));
  std::this_thread::sleep_for(std::chrono::duration<double>(kInterruptAfterS));
  ::kill(job.pid, SIGINT);
  const testing::CommandResult r = testing::WaitMpi(job, 30.0);
  EXPECT_NE(r.exit_code, 0) << r.err;
  EXPECT_NE(r.exit_code, 137) << r.err;  // not our deadline kill
  ExpectInterruptedSolution(out, r);
}

// A stop signal that reaches one rank only (kill -TERM / -INT of that process) stops the whole
// team through the status windows; every rank exits 130 (docs/INTERFACES.md "Exit codes").
TEST(MpiSolve, StopSignalOnOneRankStopsEveryRankWithExit130) {
  ASAPP_MPI_OR_SKIP();
  const std::string out = testing::TempDir() + "/out";
  const testing::MpiJob job = testing::SpawnMpi(3, LongRun(out));
  std::this_thread::sleep_for(std::chrono::duration<double>(kInterruptAfterS));
  const std::vector<pid_t> ranks = testing::DescendantsNamed(job.pid, "asapp");
  ASSERT_EQ(ranks.size(), 3u);
  ::kill(ranks.back(), SIGTERM);
  const testing::CommandResult r = testing::WaitMpi(job, 30.0);
  EXPECT_EQ(r.exit_code, 130) << r.err;
  ExpectInterruptedSolution(out, r);
}

// kill -9 of one rank: mpirun ends the whole job (no rank can finish its collectives), so the
// run's outputs are never written; with --checkpoint-period rank 0 has kept the team's newest
// snapshot on disk, rounded, and it is a real estimate (every pose, cost far below the start).
TEST(MpiSolve, ARankKilledMidRunLeavesTheCheckpoint) {
  ASAPP_MPI_OR_SKIP();
  const std::string out = testing::TempDir() + "/out";
  std::vector<std::string> args = LongRun(out);
  args.insert(args.end(), {"--checkpoint-period", "0.2"});
  const testing::MpiJob job = testing::SpawnMpi(3, args);
  std::this_thread::sleep_for(std::chrono::duration<double>(kInterruptAfterS));
  const std::vector<pid_t> ranks = testing::DescendantsNamed(job.pid, "asapp");
  ASSERT_EQ(ranks.size(), 3u);
  ::kill(ranks.back(), SIGKILL);
  const testing::CommandResult r = testing::WaitMpi(job, 30.0);
  EXPECT_NE(r.exit_code, 0) << r.err;
  const PoseGraph graph = ReadG2o(testing::DataPath("sim3_small/graph.g2o"));
  ASSERT_TRUE(std::filesystem::exists(out + "/checkpoint.g2o")) << r.err;
  const Poses poses = ReadG2oEstimate(out + "/checkpoint.g2o", graph);
  ASSERT_EQ(poses.size(), graph.num_poses());
  const double f_star = SolveCertified(graph, CertifyOptions{}).f_star;
  EXPECT_LT(MleCost(graph, poses), 1.01 * f_star) << "the checkpoint must hold the team's progress";
}

TEST(MpiSolve, CheckpointPeriodIsForMpiOnly) {
  const testing::CommandResult r = testing::RunCli({"solve", testing::DataPath("tiny_2d.g2o"), "--robots", "2",
                                                    "--checkpoint-period", "1"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--checkpoint-period"), std::string::npos) << r.err;
}

// --robust gnc-tls on 3 ranks with the default stages: in the team's rounds, over the
// certificate link (engine/process_gnc_rounds.h; the loop's stages, --gnc-stages loop, are
// tests/mpi/mpi_refine_test.cc's). Rank 0 gathers every owner's weights for outliers.csv; both
// ends of a shared edge must hold the owner's.
TEST(MpiSolve, RobustRunRejectsExactlyThePlantedOutliersWithItsStagesInRounds) {
  ASAPP_MPI_OR_SKIP();
  const std::string dir = testing::TempDir();
  std::set<std::size_t> planted;
  const std::string graph = testing::WritePlantedSurvey(dir, &planted);
  const testing::CommandResult r = testing::RunMpi(
      3, {"solve", graph, "--transport", "mpi", "--robots", "3", "--robust", "gnc-tls", "--grad-tol", "1e-4",
          "--time-limit", "60", "--out", dir + "/out", "--quiet"},
      kDeadlineS);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = Summary(dir + "/out");
  EXPECT_EQ(s["termination"], "converged") << s.dump(1);
  EXPECT_EQ(s["robust"], "gnc-tls");
  EXPECT_EQ(s["gnc_stages_in"], "rounds");
  EXPECT_EQ(s["gnc_settled"], true);
  EXPECT_EQ(s["gnc_shared_weight_mismatches"], 0) << "both ends of a shared edge must hold the owner's weight";
  EXPECT_GT(s["gnc_stages"].get<int>(), 0);
  EXPECT_GT(s["gnc_refactorizations"].get<int>(), 0);
  std::size_t rows = 0;
  const std::set<std::size_t> rejected = testing::RejectedInCsv(dir + "/out/outliers.csv", &rows);
  EXPECT_EQ(rows, ReadG2o(graph).num_measurements());
  EXPECT_EQ(rejected, planted) << "exactly the planted edges, as the threads' rounds";
  EXPECT_EQ(s["edges_rejected"].get<std::size_t>(), rejected.size());
}

// The same with per-robot files (symbol keys): the owners' weights cross the link by vertex ids,
// and each rank finds the edges in its own file.
TEST(MpiSolve, RobustRunInRoundsWithPerRobotGraphFilesRejectsThePlantedOutliers) {
  ASAPP_MPI_OR_SKIP();
  const std::string dir = testing::TempDir();
  std::set<std::size_t> planted;
  const std::string path = testing::WritePlantedSurvey(dir, &planted, 3);
  const PoseGraph graph = ReadG2o(path);
  const Partition partition = PartitionByRobotLetters(graph, 3);
  for (int k = 0; k < 3; ++k) WriteG2o(dir + "/robot_" + std::to_string(k) + ".g2o", ExtractRobotGraph(graph, partition, k));
  const testing::CommandResult r = testing::RunMpi(
      3, {"solve", path, "--transport", "mpi", "--robots", "3", "--robust", "gnc-tls", "--grad-tol", "1e-4",
          "--time-limit", "60", "--robot-graph", dir + "/robot_{robot}.g2o", "--out", dir + "/out", "--quiet"},
      kDeadlineS);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = Summary(dir + "/out");
  EXPECT_EQ(s["termination"], "converged") << s.dump(1);
  EXPECT_EQ(s["gnc_stages_in"], "rounds");
  EXPECT_EQ(s["gnc_shared_weight_mismatches"], 0) << "both ends of a shared edge must hold the owner's weight";
  std::size_t rows = 0;
  const std::set<std::size_t> rejected = testing::RejectedInCsv(dir + "/out/outliers.csv", &rows);
  EXPECT_EQ(rejected, planted);
}

// --gnc-calibrate on 3 ranks: on information 20x more conservative than the noise (as
// tests/engine/robust_solve_test.cc's calibration test) the ranks pool their kept residuals over
// the link, agree on the calibrated threshold and run their GNC again, to exactly the planted.
TEST(MpiSolve, CalibrationInRoundsRestartsEveryRankAtTheKeptResidualsThreshold) {
  ASAPP_MPI_OR_SKIP();
  const PlantedOutliers corrupted =
      PlantOutliers(testing::WithInformationScaled(testing::CalibratedSurvey2D(300, 15, 7), 0.05), 0.1, 1);
  const std::set<std::size_t> planted(corrupted.planted.begin(), corrupted.planted.end());
  const std::string dir = testing::TempDir();
  const std::string path = dir + "/planted.g2o";
  WriteG2o(path, corrupted.graph);
  const testing::CommandResult r = testing::RunMpi(
      3, {"solve", path, "--transport", "mpi", "--robots", "3", "--robust", "gnc-tls", "--gnc-calibrate", "--grad-tol",
          "1e-4", "--time-limit", "60", "--out", dir + "/out", "--quiet"},
      kDeadlineS);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = Summary(dir + "/out");
  EXPECT_EQ(s["termination"], "converged") << s.dump(1);
  EXPECT_EQ(s["gnc_calibrated"], true);
  EXPECT_GT(s["gnc_calibrated_threshold_sq"].get<double>(), 0.0);
  EXPECT_EQ(s["gnc_threshold_sq"].get<double>(), s["gnc_calibrated_threshold_sq"].get<double>())
      << "every rank's final threshold is the calibrated one";
  EXPECT_EQ(s["gnc_shared_weight_mismatches"], 0);
  std::size_t rows = 0;
  EXPECT_EQ(testing::RejectedInCsv(dir + "/out/outliers.csv", &rows), planted);
}

// `asapp bench outliers --methods async-gnc-mpi`: the bench launches each run as `MPIEXEC -n R
// asapp solve ... --transport mpi` and scores it like the threads' runs.
TEST(MpiSolve, OutlierBenchRunsTheRobotsAsMpiRanks) {
  ASAPP_MPI_OR_SKIP();
  const char* launcher = std::getenv("ASAPP_MPIEXEC");
  ASSERT_NE(launcher, nullptr) << "run through ctest (ASAPP_MPIEXEC)";
  const std::string dir = testing::TempDir(), graphs = dir + "/graphs", out = dir + "/out";
  std::filesystem::create_directories(graphs);
  WriteG2o(graphs + "/survey.g2o", testing::CalibratedSurvey2D(80, 10, 7));
  const testing::CommandResult r =
      testing::RunCli({"bench", "outliers", "--datasets", graphs, "--graphs", "survey", "--fractions", "0.3", "--seeds",
                       "1", "--robots", "3", "--methods", "async-gnc-mpi", "--mpiexec", launcher, "--time-limit", "60",
                       "--out", out, "--no-plots"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = testing::ReadCsv(out + "/outliers.csv");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].at("method"), "async-gnc-mpi");
  EXPECT_EQ(rows[0].at("status"), "ok") << rows[0].at("error");
  EXPECT_EQ(rows[0].at("recall"), "1") << "every planted edge rejected";
  EXPECT_EQ(rows[0].at("precision"), "1");
}

}  // namespace
}  // namespace asapp
