// `asapp solve --transport lcm --refine rtr`: three robot processes over udpm inside a network
// namespace made here. Once the team is initialised the robots take trust-region steps in rounds
// over the lossy `<team>/verify` link (separator blocks between neighbours, team sums through
// robot 0, re-sends while waiting); with --robust gnc-tls each robot's GNC stages run in those
// rounds. The refined result must reach the centralized optimum, and the robust one must reject
// exactly the planted outliers with both ends of every shared edge at the owner's weight.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <chrono>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "netns_util.h"
#include "testing/robust_test_util.h"
#include "testing/test_util.h"

namespace asapp::testing {
namespace {

constexpr int kRobots = 3;
constexpr double kRunDeadline = 90.0;  // seconds a robot process may take before it is killed

struct TeamRun {
  std::string logs;
  std::vector<int> exits;
};

std::vector<std::string> RobotArgs(int k, const std::vector<std::string>& solve, const std::string& out,
                                   const std::string& time_limit = "60") {
  std::vector<std::string> a = {CliPath(), "solve"};
  a.insert(a.end(), solve.begin(), solve.end());
  a.insert(a.end(), {"--transport", "lcm", "--robots", std::to_string(kRobots), "--robot", std::to_string(k), "--lcm-url",
                     "udpm://239.255.76.67:7667?ttl=0", "--out", out, "--time-limit", time_limit, "--refine", "rtr"});
  if (k == 0) a.push_back("--gather");
  return a;
}

TeamRun RunTeam(const HostNamespace& ns, const std::string& dir, const std::vector<std::string>& solve,
                const std::string& out) {
  TeamRun run;
  std::vector<std::unique_ptr<Child>> robots;
  for (int k = kRobots - 1; k >= 0; --k)  // robot 0 last: the others wait for its lift
    robots.push_back(std::make_unique<Child>(ns.name(), RobotArgs(k, solve, out), dir + "/log" + std::to_string(k)));
  for (auto& r : robots) run.exits.push_back(r->Wait(kRunDeadline));
  for (int k = 0; k < kRobots; ++k) run.logs += "--- robot " + std::to_string(k) + "\n" + ReadText(dir + "/log" + std::to_string(k));
  return run;
}

nlohmann::json Summary(const std::string& out, const std::string& logs) {
  const std::string text = ReadText(out + "/summary.json");
  EXPECT_FALSE(text.empty()) << "robot 0 wrote no summary.json\n" << logs;
  return text.empty() ? nlohmann::json::object() : nlohmann::json::parse(text);
}

TEST(LcmRefine, ThreeProcessesRefineInRoundsToTheOptimumUnderLoss) {
  ASAPP_NAMESPACES_OR_SKIP();
  HostNamespace ns;
  ASSERT_TRUE(ns.ok()) << "could not set up namespace " << ns.name();
  const std::string dir = TempDir(), out = dir + "/out";
  const CommandResult sim = RunCli({"simulate", "--robots", "3", "--poses-per-robot", "20", "--seed", "11", "--out",
                                    dir + "/sim3", "--quiet"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const TeamRun run = RunTeam(
      ns, dir, {dir + "/sim3/graph.g2o", "--team", "f" + std::to_string(getpid()), "--drop-rate", "0.2", "--grad-tol", "1e-4"},
      out);
  for (int e : run.exits) EXPECT_EQ(e, 0) << run.logs;
  EXPECT_NE(run.logs.find("rounds: iteration"), std::string::npos) << "progress lines from the rounds\n" << run.logs;
  const nlohmann::json s = Summary(out, run.logs);
  ASSERT_TRUE(s.contains("refine")) << run.logs;
  EXPECT_EQ(s.value("termination", ""), "converged") << run.logs;
  EXPECT_EQ(s["refine"].value("method", ""), "rtr");
  EXPECT_EQ(s["refine"].value("termination", ""), "gradient_tolerance") << run.logs;
  EXPECT_GT(s["refine"].value("iterations", 0), 0);
  const CommandResult c = RunCli({"certify", dir + "/sim3/graph.g2o", "--out", dir + "/c", "--quiet"});
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const nlohmann::json cs = nlohmann::json::parse(ReadText(dir + "/c/summary.json"));
  EXPECT_NEAR(s["cost"].get<double>(), cs["f_star"].get<double>(), 1e-6 * cs["f_star"].get<double>()) << run.logs;
}

TEST(LcmRefine, RobustStagesInRoundsRejectExactlyThePlantedOutliers) {
  ASAPP_NAMESPACES_OR_SKIP();
  HostNamespace ns;
  ASSERT_TRUE(ns.ok()) << "could not set up namespace " << ns.name();
  const std::string dir = TempDir(), out = dir + "/out";
  std::set<std::size_t> planted;
  const std::string graph = WritePlantedSurvey(dir, &planted);
  const TeamRun run = RunTeam(
      ns, dir, {graph, "--team", "g" + std::to_string(getpid()), "--robust", "gnc-tls", "--grad-tol", "1e-4"}, out);
  for (int e : run.exits) EXPECT_EQ(e, 0) << run.logs;
  const nlohmann::json s = Summary(out, run.logs);
  EXPECT_EQ(s.value("termination", ""), "converged") << run.logs;
  EXPECT_EQ(s.value("gnc_stages_in", ""), "rounds") << run.logs;
  EXPECT_EQ(s.value("gnc_settled", false), true);
  EXPECT_EQ(s.value("gnc_shared_weight_mismatches", -1), 0) << "both ends of a shared edge must hold the owner's weight";
  EXPECT_NE(run.logs.find("gnc stage"), std::string::npos) << run.logs;
  std::size_t rows = 0;
  const std::set<std::size_t> rejected = RejectedInCsv(out + "/outliers.csv", &rows);
  EXPECT_GT(rows, planted.size());
  EXPECT_EQ(rejected, planted) << run.logs;
}

// A robot killed in the middle of the rounds: the others' link waits end at its timeout and they
// go on in the asynchronous loop; the restarted robot meets nobody in its own rounds, goes on in
// the loop too, and the team still converges to the optimum with every robot's poses gathered.
TEST(LcmRefine, ARobotKilledInTheRoundsRestartsAndTheTeamStillConverges) {
  ASAPP_NAMESPACES_OR_SKIP();
  HostNamespace ns;
  ASSERT_TRUE(ns.ok()) << "could not set up namespace " << ns.name();
  const std::string dir = TempDir(), out = dir + "/out";
  // Large enough that the rounds take seconds under 20% loss.
  const CommandResult sim = RunCli({"simulate", "--robots", "3", "--poses-per-robot", "200", "--seed", "5",
                                    "--rotation-noise-deg", "5", "--out", dir + "/sim", "--quiet"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  // Two 10 s link timeouts (the others', then the restarted robot's own) before the loop under 20%
  // loss: a longer limit than the other runs'.
  const std::string kSlowLimit = "120";
  constexpr double kSlowDeadline = 180.0;
  const std::vector<std::string> solve = {dir + "/sim/graph.g2o", "--team", "k" + std::to_string(getpid()),
                                          "--drop-rate", "0.2", "--grad-tol", "1e-2"};
  auto r2 = std::make_unique<Child>(ns.name(), RobotArgs(2, solve, out, kSlowLimit), dir + "/log2.first");
  Child r1(ns.name(), RobotArgs(1, solve, out, kSlowLimit), dir + "/log1");
  Child r0(ns.name(), RobotArgs(0, solve, out, kSlowLimit), dir + "/log0");
  // Kill robot 2 once it reports the rounds' first step.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(40);
  while (ReadText(dir + "/log2.first").find("rounds: iteration") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  int status = 0;
  ASSERT_EQ(waitpid(r2->pid(), &status, WNOHANG), 0) << "robot 2 ended before it could be killed\n"
                                                      << ReadText(dir + "/log2.first");
  r2->Kill();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  Child again(ns.name(), RobotArgs(2, solve, out, kSlowLimit), dir + "/log2");
  EXPECT_EQ(again.Wait(kSlowDeadline), 0);
  EXPECT_EQ(r1.Wait(kSlowDeadline), 0);
  EXPECT_EQ(r0.Wait(kSlowDeadline), 0);
  std::string logs;
  for (const char* log : {"log0", "log1", "log2.first", "log2"}) logs += std::string("--- ") + log + "\n" + ReadText(dir + "/" + log);
  EXPECT_NE(ReadText(dir + "/log0").find("link failed"), std::string::npos) << "the rounds must have been cut\n" << logs;
  const nlohmann::json s = Summary(out, logs);
  EXPECT_EQ(s.value("termination", ""), "converged") << logs;
  const CommandResult c = RunCli({"certify", dir + "/sim/graph.g2o", "--out", dir + "/c", "--quiet"});
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const nlohmann::json cs = nlohmann::json::parse(ReadText(dir + "/c/summary.json"));
  EXPECT_NEAR(s.value("cost", 0.0), cs["f_star"].get<double>(), 1e-4 * cs["f_star"].get<double>()) << logs;
}

}  // namespace
}  // namespace asapp::testing
