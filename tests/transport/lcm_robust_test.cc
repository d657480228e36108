// `asapp solve --transport lcm --robust gnc-tls`: three robot processes over udpm inside a network
// namespace made here (lo with a multicast route, ttl=0). The owners' weights ride on their
// separator messages, the GNC fields on the status messages, and robot 0 gathers every robot's
// weights (--gather) into outliers.csv: the planted outliers of a small graph must be rejected and
// both ends of every shared edge must end with the owner's weight.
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

/// Robot k's command line for `graph` (robot 0 gathers), plus `extra`.
std::vector<std::string> RobotArgs(int k, const std::string& graph, const std::string& team, const std::string& out,
                                   const std::vector<std::string>& extra = {}) {
  std::vector<std::string> a = {CliPath(), "solve", graph, "--transport", "lcm", "--robots", std::to_string(kRobots),
                                "--robot", std::to_string(k), "--lcm-url", "udpm://239.255.76.67:7667?ttl=0",
                                "--team", team, "--out", out, "--time-limit", "60", "--grad-tol", "1e-4",
                                "--robust", "gnc-tls"};
  if (k == 0) a.push_back("--gather");
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

TEST(LcmRobust, ThreeProcessesRejectThePlantedOutliers) {
  ASAPP_NAMESPACES_OR_SKIP();
  HostNamespace ns;
  ASSERT_TRUE(ns.ok()) << "could not set up namespace " << ns.name();
  const std::string dir = TempDir(), out = dir + "/out", team = "r" + std::to_string(getpid());
  std::set<std::size_t> planted;
  const std::string graph = WritePlantedSurvey(dir, &planted);
  std::vector<std::unique_ptr<Child>> robots;
  for (int k = kRobots - 1; k >= 0; --k)  // robot 0 last: the others wait for its lift
    robots.push_back(std::make_unique<Child>(ns.name(), RobotArgs(k, graph, team, out), dir + "/log" + std::to_string(k)));
  std::string logs;
  for (auto& r : robots) EXPECT_EQ(r->Wait(kRunDeadline), 0);
  for (int k = 0; k < kRobots; ++k) logs += "--- robot " + std::to_string(k) + "\n" + ReadText(dir + "/log" + std::to_string(k));
  const std::string text = ReadText(out + "/summary.json");
  ASSERT_FALSE(text.empty()) << "robot 0 wrote no summary.json\n" << logs;
  const nlohmann::json s = nlohmann::json::parse(text);
  EXPECT_EQ(s.value("termination", ""), "converged") << logs;
  EXPECT_EQ(s.value("robust", ""), "gnc-tls");
  EXPECT_EQ(s.value("gnc_settled", false), true);
  EXPECT_EQ(s.value("gnc_shared_weight_mismatches", -1), 0) << "both ends of a shared edge must hold the owner's weight";
  EXPECT_GT(s.value("gnc_stages", 0), 0);
  std::size_t rows = 0;
  const std::set<std::size_t> rejected = RejectedInCsv(out + "/outliers.csv", &rows);
  EXPECT_GT(rows, planted.size());
  for (std::size_t e : planted) EXPECT_EQ(rejected.count(e), 1u) << "planted edge " << e << " kept\n" << logs;
  EXPECT_LE(rejected.size(), planted.size() + 2) << "inliers rejected with the outliers";
}

// A robot killed mid-run and restarted re-learns its weights: it reruns its own stages (its
// owned edges start at weight 1 again) and takes the owners' weights of its shared edges from
// their next separators; the team still rejects the planted edges and agrees on every weight.
TEST(LcmRobust, ARestartedRobotRelearnsItsWeights) {
  ASAPP_NAMESPACES_OR_SKIP();
  HostNamespace ns;
  ASSERT_TRUE(ns.ok()) << "could not set up namespace " << ns.name();
  const std::string dir = TempDir(), out = dir + "/out", team = "rr" + std::to_string(getpid());
  std::set<std::size_t> planted;
  const std::string graph = WritePlantedSurvey(dir, &planted);
  // --rate 500: slow enough to restart robot 2 mid-run.
  auto args = [&](int k) { return RobotArgs(k, graph, team, out, {"--rate", "500"}); };
  auto r2 = std::make_unique<Child>(ns.name(), args(2), dir + "/log2.first");
  Child r1(ns.name(), args(1), dir + "/log1");
  Child r0(ns.name(), args(0), dir + "/log0");
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  int status = 0;
  ASSERT_EQ(waitpid(r2->pid(), &status, WNOHANG), 0) << "robot 2 ended before it could be killed";
  r2->Kill();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  Child again(ns.name(), args(2), dir + "/log2");
  std::string logs;
  EXPECT_EQ(again.Wait(kRunDeadline), 0);
  EXPECT_EQ(r1.Wait(kRunDeadline), 0);
  EXPECT_EQ(r0.Wait(kRunDeadline), 0);
  for (const char* log : {"log0", "log1", "log2.first", "log2"}) logs += std::string("--- ") + log + "\n" + ReadText(dir + "/" + log);
  EXPECT_NE(ReadText(dir + "/log1").find("robot 2 restarted"), std::string::npos) << logs;
  const std::string text = ReadText(out + "/summary.json");
  ASSERT_FALSE(text.empty()) << logs;
  const nlohmann::json s = nlohmann::json::parse(text);
  EXPECT_EQ(s.value("termination", ""), "converged") << logs;
  EXPECT_EQ(s.value("gnc_settled", false), true);
  EXPECT_EQ(s.value("gnc_shared_weight_mismatches", -1), 0) << logs;
  std::size_t rows = 0;
  const std::set<std::size_t> rejected = RejectedInCsv(out + "/outliers.csv", &rows);
  for (std::size_t e : planted) EXPECT_EQ(rejected.count(e), 1u) << "planted edge " << e << " kept";
  EXPECT_LE(rejected.size(), planted.size() + 2) << "inliers rejected with the outliers";
}

}  // namespace
}  // namespace asapp::testing
