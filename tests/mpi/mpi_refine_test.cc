// `mpiexec -n N asapp solve ... --transport mpi --refine rtr` end to end: the team meets after its
// in-loop initialisation, refines in lockstep rounds over the ranks' link (engine/process_refine.h)
// and ends converged at the certified optimum at the team's global gradnorm; a robust run goes on
// to its GNC stages and rejects the planted outliers; a time limit inside the rounds stops every
// rank (no rank left waiting). Every run has a deadline.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "asapp/engine/executors.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/solver/certifying_solver.h"
#include "mpi_test_util.h"
#include "testing/robust_test_util.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

constexpr double kGradTol = 1e-4;
constexpr double kGapBound = 1e-6;  // relative optimality gap against the certified f*
constexpr double kDeadlineS = 150.0;

nlohmann::json Summary(const std::string& out) {
  return nlohmann::json::parse(testing::ReadText(out + "/summary.json"));
}

class MpiRefine : public ::testing::TestWithParam<int> {};

TEST_P(MpiRefine, ConvergesInRoundsToTheCertifiedOptimum) {
  ASAPP_MPI_OR_SKIP();
  const int robots = GetParam();
  const std::string tmp = testing::TempDir();
  const std::string graph = testing::DataPath(robots == 5 ? "sim5/graph.g2o" : "sim3_small/graph.g2o");
  const CertifySummary certified = SolveCertified(ReadG2o(graph), CertifyOptions{});
  ASSERT_TRUE(certified.certified);
  const std::string out = tmp + "/refine";
  const testing::CommandResult r = testing::RunMpi(
      robots, {"solve", graph, "--transport", "mpi", "--robots", std::to_string(robots), "--refine", "rtr", "--grad-tol",
               std::to_string(kGradTol), "--time-limit", "60", "--out", out, "--quiet", "--f-star",
               std::to_string(certified.f_star), "--trace-period", "0.001"},
      kDeadlineS);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = Summary(out);
  EXPECT_EQ(s["termination"], "converged") << s.dump(1);
  EXPECT_EQ(s["refine"]["method"], "rtr");
  EXPECT_EQ(s["refine"]["termination"], "gradient_tolerance");
  EXPECT_GT(s["refine"]["tcg_iterations"].get<double>(), 0);
  EXPECT_GE(s["refine"]["exchanges"].get<double>(), s["refine"]["tcg_iterations"].get<double>());
  EXPECT_LE(s["gradnorm"].get<double>(), kGradTol) << "converged means the team's global gradnorm";
  EXPECT_LT(s["optimality_gap"].get<double>(), kGapBound * certified.f_star);
  ASSERT_EQ(s["robots"].size(), static_cast<std::size_t>(robots));
  for (const auto& robot : s["robots"]) {
    ASSERT_TRUE(robot["local_gradnorm"].is_number()) << robot.dump();
    EXPECT_LE(robot["local_gradnorm"].get<double>(), kGradTol) << "its block of the rounds' last gradient";
  }
  // The rounds' own samples reach trace.csv (team sums, no poses gathered): rows before the final
  // one that are already far below the start's gradnorm (the loop before the rounds never gets there).
  const auto trace = testing::ReadCsv(out + "/trace.csv");
  ASSERT_GE(trace.size(), 3u);
  const double first = std::stod(trace.front().at("gradnorm"));
  int low = 0;
  for (std::size_t k = 0; k + 1 < trace.size(); ++k) low += std::stod(trace[k].at("gradnorm")) <= 1e-2 * first ? 1 : 0;
  EXPECT_GE(low, 1) << "no trace sample from inside the rounds";
}

INSTANTIATE_TEST_SUITE_P(Ranks, MpiRefine, ::testing::Values(3, 5));

TEST(MpiRefine, TheChordalStartRunsInRoundsToTheInProcessKrylovStart) {
  // Every rank solves the chordal relaxation by conjugate gradients over the link, from its own
  // frame (no spanning tree); the threads executor's Krylov start comes from the tree: the same
  // linear systems, solved to 1e-8, so the same start. --chordal-solver jacobi keeps the loop's
  // asynchronous Jacobi steps. On mpi initial_lifted_cost is the first gathered snapshot, so a
  // clock of 0.001 Hz keeps the robots from updating before it (and the run, ended by its time
  // limit before any update, still reports every robot).
  ASAPP_MPI_OR_SKIP();
  constexpr int kRobots = 5;
  constexpr double kStartAgreement = 1e-6;  // relative, initial lifted cost
  const std::string tmp = testing::TempDir();
  const std::string graph = testing::DataPath("sim5/graph.g2o");
  SolveOptions o;
  o.executor = ExecutorKind::kThreads;
  o.robots = kRobots;
  o.refine = TeamRefine::kNone;
  o.time_limit = 0.01;
  o.progress_period = 0.0;
  const SolveResult threads = SolveInProcess(ReadG2o(graph), o, nullptr);
  ASSERT_TRUE(std::isfinite(threads.initial_lifted_cost)) << threads.message;
  for (const std::string solver : {"auto", "jacobi"}) {
    SCOPED_TRACE(solver);
    const std::string out = tmp + "/chordal_" + solver;
    const testing::CommandResult r = testing::RunMpi(
        kRobots, {"solve", graph, "--transport", "mpi", "--robots", std::to_string(kRobots), "--chordal-solver", solver,
                  "--refine", "none", "--rate", "0.001", "--time-limit", "1", "--out", out, "--quiet"},
        kDeadlineS);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const nlohmann::json s = Summary(out);
    ASSERT_TRUE(s["initial_lifted_cost"].is_number()) << s.dump(1);
    const double start = s["initial_lifted_cost"].get<double>();
    EXPECT_GT(s["init_messages"].get<double>(), 0);
    if (solver == "auto") {
      EXPECT_NEAR(start, threads.initial_lifted_cost, kStartAgreement * threads.initial_lifted_cost);
    } else {
      EXPECT_GT(start, threads.initial_lifted_cost * (1.0 + kStartAgreement))
          << "the Jacobi steps stop at their own tolerance, short of the CG solution";
    }
  }
}

// With --gnc-stages loop: the rounds refine the plain problem, then the asynchronous loop runs
// the stages (the owners' weights in the separator windows, the GNC fields in the status windows).
TEST(MpiRefine, ARobustRunRefinesThePlainProblemThenTheLoopRejectsThePlantedOutliers) {
  ASAPP_MPI_OR_SKIP();
  const std::string dir = testing::TempDir();
  std::set<std::size_t> planted;
  const std::string graph = testing::WritePlantedSurvey(dir, &planted);
  const testing::CommandResult r = testing::RunMpi(
      3, {"solve", graph, "--transport", "mpi", "--robots", "3", "--refine", "rtr", "--robust", "gnc-tls", "--gnc-stages",
          "loop", "--grad-tol", "1e-4", "--time-limit", "60", "--out", dir + "/out", "--quiet"},
      kDeadlineS);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = Summary(dir + "/out");
  EXPECT_EQ(s["termination"], "converged") << s.dump(1);
  EXPECT_EQ(s["refine"]["method"], "rtr");
  EXPECT_GT(s["refine"]["tcg_iterations"].get<double>(), 0);
  EXPECT_EQ(s["gnc_stages_in"], "loop");
  EXPECT_GT(s["gnc_stages"].get<double>(), 0);
  EXPECT_EQ(s["gnc_shared_weight_mismatches"], 0);
  std::size_t rows = 0;
  const std::set<std::size_t> rejected = testing::RejectedInCsv(dir + "/out/outliers.csv", &rows);
  for (std::size_t e : planted) EXPECT_EQ(rejected.count(e), 1u) << "planted edge " << e << " kept";
  EXPECT_LE(rejected.size(), planted.size() + 2) << "inliers rejected with the outliers";
}

TEST(MpiRefine, ATimeLimitInsideTheRoundsStopsEveryRank) {
  ASAPP_MPI_OR_SKIP();
  const std::string tmp = testing::TempDir();
  const std::string graph = testing::DataPath("sim5/graph.g2o");
  // A gradient tolerance the rounds cannot reach in the time left after the initialisation.
  const testing::CommandResult r =
      testing::RunMpi(5, {"solve", graph, "--transport", "mpi", "--robots", "5", "--refine", "rtr", "--grad-tol", "1e-300",
                          "--time-limit", "3", "--out", tmp + "/out", "--quiet"},
                      kDeadlineS);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = Summary(tmp + "/out");
  EXPECT_EQ(s["termination"], "time_limit") << s.dump(1);
  EXPECT_EQ(s["refine"]["method"], "rtr");
  EXPECT_TRUE(std::isfinite(s["cost"].get<double>()));
}

}  // namespace
}  // namespace asapp
