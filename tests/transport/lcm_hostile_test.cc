// A hostile peer on the team's network (docs/SECURITY.md): three robot processes of data/sim3_small
// and a fourth process, asapp_lcm_forge, publishing forgeries the whole run, all inside a network
// namespace made here. With a team key the result is what a clean run gives (converged at the
// certified optimum) and the forgeries were dropped as unauthenticated. Without a key the
// admission rules still stop the lockout (the team converges instead of running to its time
// limit) and the forged gather (robot 0 ignores final sets that do not fit its last evaluated
// snapshot, and writes the real ones).
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "asapp/graph/g2o_io.h"
#include "asapp/problem/evaluation.h"
#include "asapp/solver/certifying_solver.h"
#include "lcm_test_util.h"
#include "netns_util.h"
#include "testing/test_util.h"

namespace asapp::testing {
namespace {

constexpr int kRobots = 3;
constexpr double kRunDeadline = 90.0;
constexpr double kForgeSeconds = 8.0;  // longer than a run of this graph: forgeries all along
const char* kUrl = "udpm://239.255.76.67:7667?ttl=0";

const std::string& Graph() { return Sim3Graph(); }
double FStar() { return Sim3FStar(); }

struct TeamRun {
  std::vector<int> codes;
  std::string logs;
};

TeamRun RunTeam(const std::string& dir, const std::string& team, const std::string& key, const std::string& mode) {
  HostNamespace ns;
  EXPECT_TRUE(ns.ok());
  Child forger(ns.name(),
               {ASAPP_LCM_FORGE_PATH, kUrl, team, Graph(), std::to_string(kRobots), std::to_string(kForgeSeconds), mode},
               dir + "/forger.out");
  std::vector<std::unique_ptr<Child>> robots;
  for (int k = kRobots - 1; k >= 0; --k) {
    std::vector<std::string> a = {CliPath(), "solve", Graph(), "--transport", "lcm", "--robots", std::to_string(kRobots),
                                  "--robot", std::to_string(k), "--lcm-url", kUrl, "--team", team, "--out",
                                  dir + "/out", "--time-limit", "40", "--grad-tol", "1e-4"};
    if (!key.empty()) a.insert(a.end(), {"--team-key", key});
    if (k == 0) a.insert(a.end(), {"--gather", "--trace-snapshots"});
    robots.push_back(std::make_unique<Child>(ns.name(), a, dir + "/log" + std::to_string(k)));
  }
  TeamRun run;
  run.codes.assign(kRobots, -1);
  for (int i = 0; i < kRobots; ++i) run.codes[static_cast<std::size_t>(kRobots - 1 - i)] = robots[static_cast<std::size_t>(i)]->Wait(kRunDeadline);
  forger.Wait(kForgeSeconds + 10.0);
  for (int k = 0; k < kRobots; ++k) run.logs += "--- robot " + std::to_string(k) + "\n" + ReadText(dir + "/log" + std::to_string(k));
  run.logs += "--- forger\n" + ReadText(dir + "/forger.out");
  return run;
}

nlohmann::json Json(const std::string& path) {
  const std::string text = ReadText(path);
  return text.empty() ? nlohmann::json() : nlohmann::json::parse(text, nullptr, false);
}

TEST(LcmHostile, AKeyedTeamIgnoresEveryForgery) {
  ASAPP_NAMESPACES_OR_SKIP();
  const std::string dir = TempDir(), key = dir + "/team.key";
  std::ofstream(key) << "0123456789abcdef0123456789abcdef\n";
  ::chmod(key.c_str(), 0600);
  const TeamRun run = RunTeam(dir, "hk" + std::to_string(getpid()), key, "keyed");
  for (int k = 0; k < kRobots; ++k) EXPECT_EQ(run.codes[static_cast<std::size_t>(k)], 0) << "robot " << k << "\n" << run.logs;
  const nlohmann::json s = Json(dir + "/out/summary.json");
  ASSERT_TRUE(s.is_object()) << run.logs;
  EXPECT_EQ(s.value("termination", ""), "converged") << run.logs;
  const PoseGraph graph = ReadG2o(Graph());
  const double cost = MleCost(graph, ReadG2oEstimate(dir + "/out/solution.g2o", graph));
  EXPECT_LT(cost - FStar(), 1e-5 * FStar()) << "a forgery changed the result";
  std::uint64_t unauthenticated = 0;
  for (int k = 0; k < kRobots; ++k) {
    const nlohmann::json own = Json(dir + "/out/robot_" + std::to_string(k) + ".summary.json");
    ASSERT_TRUE(own.is_object());
    EXPECT_TRUE(own["lcm"].value("authenticated", false));
    unauthenticated += own["lcm"].value("unauthenticated", 0ull);
  }
  EXPECT_GT(unauthenticated, 100u) << "the forgeries must have arrived and been dropped\n" << run.logs;
  EXPECT_NE(ReadText(dir + "/forger.out").find("replayed"), std::string::npos);
}

TEST(LcmHostile, WithoutAKeyAdmissionStopsTheLockoutAndTheForgedGather) {
  ASAPP_NAMESPACES_OR_SKIP();
  const std::string dir = TempDir();
  const TeamRun run = RunTeam(dir, "hu" + std::to_string(getpid()), "", "unkeyed");
  // No lockout: robots 1 and 2 converge (before, robot 1's real messages went stale and the team
  // ran to its time limit).
  for (int k = 1; k < kRobots; ++k) {
    EXPECT_EQ(run.codes[static_cast<std::size_t>(k)], 0) << "robot " << k << "\n" << run.logs;
    const nlohmann::json own = Json(dir + "/out/robot_" + std::to_string(k) + ".summary.json");
    ASSERT_TRUE(own.is_object()) << run.logs;
    EXPECT_EQ(own.value("termination", ""), "converged") << run.logs;
  }
  const nlohmann::json zero = Json(dir + "/out/robot_0.summary.json");
  ASSERT_TRUE(zero.is_object()) << run.logs;
  EXPECT_GT(zero["lcm"].value("implausible", 0ull), 0u) << run.logs;
  // The gather: robot 0 ignores the forged final sets (they do not fit its last evaluated
  // snapshot) and writes the real ones: the optimum.
  EXPECT_EQ(run.codes[0], 0) << run.logs;
  EXPECT_NE(run.logs.find("ignored robot 1's final poses"), std::string::npos) << run.logs;
  const PoseGraph graph = ReadG2o(Graph());
  const double cost = MleCost(graph, ReadG2oEstimate(dir + "/out/solution.g2o", graph));
  EXPECT_LT(cost - FStar(), 1e-5 * FStar()) << "a forged final set reached solution.g2o\n" << run.logs;
}

}  // namespace
}  // namespace asapp::testing
