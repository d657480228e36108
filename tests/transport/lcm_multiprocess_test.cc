// `asapp solve --transport lcm`: one robot per process over udpm, inside network namespaces made
// here (one host: lo with a multicast route, ttl=0; three hosts: veth pairs on a bridge, ttl=1).
// Each test compares the team's estimate with the certified optimum of data/sim3_small (3 robots).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "asapp/graph/g2o_io.h"
#include "asapp/graph/robot_graph.h"
#include "asapp/problem/evaluation.h"
#include "asapp/solver/certifying_solver.h"
#include "lcm_test_util.h"
#include "netns_util.h"
#include "testing/test_util.h"

namespace asapp::testing {
namespace {

constexpr int kRobots = 3;
constexpr double kRunDeadline = 60.0;  // seconds a robot process may take before it is killed

const std::string& Graph() { return Sim3Graph(); }
double FStar() { return Sim3FStar(); }

std::string Team() {
  static int n = 0;
  return "t" + std::to_string(getpid()) + "x" + std::to_string(n++);
}

std::vector<std::string> SolveArgs(int robot, const std::string& url, const std::string& team, const std::string& out,
                                   std::vector<std::string> extra) {
  char f_star[64];
  std::snprintf(f_star, sizeof(f_star), "%.17g", FStar());
  std::vector<std::string> a = {CliPath(), "solve", Graph(), "--transport", "lcm", "--robots", std::to_string(kRobots),
                                "--robot", std::to_string(robot), "--lcm-url", url, "--team", team, "--out", out,
                                "--time-limit", "40", "--grad-tol", "1e-4", "--f-star", f_star};
  if (robot == 0) a.push_back("--gather");
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

nlohmann::json ReadJson(const std::string& path) {
  const std::string text = ReadText(path);
  if (text.empty()) return nlohmann::json();
  return nlohmann::json::parse(text, nullptr, false);
}

/// The team's result as robot 0 gathered it, and as the robots' own files say.
void ExpectOptimal(const std::string& out, const std::string& logs) {
  const nlohmann::json summary = ReadJson(out + "/summary.json");
  ASSERT_TRUE(summary.is_object()) << "robot 0 wrote no summary.json\n" << logs;
  EXPECT_EQ(summary.value("termination", ""), "converged") << logs;
  ASSERT_TRUE(summary["optimality_gap"].is_number()) << summary.dump(2);
  EXPECT_LT(summary["optimality_gap"].get<double>(), 1e-5 * FStar()) << summary.dump(2);
  ASSERT_EQ(summary["robots"].size(), static_cast<std::size_t>(kRobots));
  // Each robot's own part, rounded with robot 0's anchor, must fit together into the optimum too.
  std::string merged;
  for (int k = 0; k < kRobots; ++k) merged += ReadText(out + "/robot_" + std::to_string(k) + ".g2o");
  const std::string path = WriteFile(out, "merged.g2o", merged);
  const PoseGraph graph = ReadG2o(Graph());
  const double cost = MleCost(graph, ReadG2oEstimate(path, graph));
  EXPECT_LT(cost - FStar(), 1e-5 * FStar()) << "per-robot outputs: cost " << cost;
}

std::string Logs(const std::string& dir) {
  std::string all;
  for (int k = 0; k < kRobots; ++k) all += "--- robot " + std::to_string(k) + "\n" + ReadText(dir + "/log" + std::to_string(k));
  return all;
}

TEST(LcmMultiProcess, OneHostTeamConvergesToTheCertifiedOptimum) {
  ASAPP_NAMESPACES_OR_SKIP();
  HostNamespace ns;
  ASSERT_TRUE(ns.ok()) << "could not set up namespace " << ns.name();
  const std::string dir = TempDir(), out = dir + "/out", team = Team();
  std::vector<std::unique_ptr<Child>> robots;
  for (int k = kRobots - 1; k >= 0; --k)  // robot 0 last: the others wait for its lift
    robots.push_back(std::make_unique<Child>(
        ns.name(),
        SolveArgs(k, "udpm://239.255.76.67:7667?ttl=0", team, out,
                  // The asynchronous loop from the start (no rounds): its snapshots trace the descent.
                  k == 0 ? std::vector<std::string>{"--trace-snapshots", "--refine", "none"}
                         : std::vector<std::string>{"--refine", "none"}),
        dir + "/log" + std::to_string(k)));
  for (auto& r : robots) EXPECT_EQ(r->Wait(kRunDeadline), 0) << Logs(dir);
  ExpectOptimal(out, Logs(dir));
  // The evaluation trace from shared snapshots: several samples, the global gradnorm falling.
  std::istringstream trace(ReadText(out + "/trace.csv"));
  std::string line;
  std::vector<double> gradnorms;
  std::getline(trace, line);
  while (std::getline(trace, line)) {
    std::istringstream fields(line);
    std::string time, updates, cost, gradnorm;
    std::getline(fields, time, ',');
    std::getline(fields, updates, ',');
    std::getline(fields, cost, ',');
    std::getline(fields, gradnorm, ',');
    gradnorms.push_back(std::stod(gradnorm));
  }
  ASSERT_GE(gradnorms.size(), 3u) << ReadText(out + "/trace.csv");
  EXPECT_LT(gradnorms.back(), 1e-2 * gradnorms.front());
}

/// Per-robot graph files for robots 1..N-1 (robot 0 keeps the whole graph to gather).
std::vector<std::string> RobotGraphs(const std::string& dir) {
  const PoseGraph graph = ReadG2o(Graph());
  const Partition partition = PartitionGraph(graph, 0);
  std::vector<std::string> files(kRobots);
  for (int k = 1; k < kRobots; ++k) {
    files[static_cast<std::size_t>(k)] = dir + "/robot_graph_" + std::to_string(k) + ".g2o";
    WriteG2o(files[static_cast<std::size_t>(k)], ExtractRobotGraph(graph, partition, k));
  }
  return files;
}

std::vector<std::string> HostArgs(int k, const std::string& team, const std::string& out,
                                  const std::vector<std::string>& graphs, std::vector<std::string> extra) {
  if (k > 0) {
    extra.push_back("--robot-graph");
    extra.push_back(graphs[static_cast<std::size_t>(k)]);
  }
  return SolveArgs(k, "udpm://239.255.76.67:7667?ttl=1", team, out, extra);
}

TEST(LcmMultiProcess, ThreeHostsConvergeUnderThirtyPercentLoss) {
  ASAPP_NAMESPACES_OR_SKIP();
  BridgedHosts hosts(kRobots);
  ASSERT_TRUE(hosts.ok()) << "could not set up the bridged namespaces";
  const std::string dir = TempDir(), out = dir + "/out", team = Team();
  const std::vector<std::string> graphs = RobotGraphs(dir);
  std::vector<std::unique_ptr<Child>> robots;
  for (int k = kRobots - 1; k >= 0; --k)
    robots.push_back(std::make_unique<Child>(hosts.host(k), HostArgs(k, team, out, graphs, {"--drop-rate", "0.3"}),
                                             dir + "/log" + std::to_string(k)));
  for (auto& r : robots) EXPECT_EQ(r->Wait(kRunDeadline), 0) << Logs(dir);
  ExpectOptimal(out, Logs(dir));
  const nlohmann::json own = ReadJson(out + "/robot_1.summary.json");
  ASSERT_TRUE(own.is_object());
  const double received = own["lcm"]["messages_received"].get<double>();
  EXPECT_NEAR(own["lcm"]["injected_drops"].get<double>() / received, 0.3, 0.05) << own.dump(2);
}

TEST(LcmMultiProcess, ThreeHostsRobotKilledAndRestartedMidRunRejoins) {
  ASAPP_NAMESPACES_OR_SKIP();
  BridgedHosts hosts(kRobots);
  ASSERT_TRUE(hosts.ok()) << "could not set up the bridged namespaces";
  const std::string dir = TempDir(), out = dir + "/out", team = Team();
  const std::vector<std::string> graphs = RobotGraphs(dir);
  const std::vector<std::string> slow = {"--rate", "100"};  // several seconds of optimisation
  std::unique_ptr<Child> r2 = std::make_unique<Child>(hosts.host(2), HostArgs(2, team, out, graphs, slow), dir + "/log2.first");
  Child r1(hosts.host(1), HostArgs(1, team, out, graphs, slow), dir + "/log1");
  Child r0(hosts.host(0), HostArgs(0, team, out, graphs, slow), dir + "/log0");
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  int status = 0;
  ASSERT_EQ(waitpid(r2->pid(), &status, WNOHANG), 0) << "robot 2 ended before it could be killed";
  r2->Kill();
  EXPECT_EQ(r2->Wait(5.0), 128 + SIGKILL);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  Child again(hosts.host(2), HostArgs(2, team, out, graphs, slow), dir + "/log2");
  EXPECT_EQ(again.Wait(kRunDeadline), 0) << Logs(dir);
  EXPECT_EQ(r1.Wait(kRunDeadline), 0) << Logs(dir);
  EXPECT_EQ(r0.Wait(kRunDeadline), 0) << Logs(dir);
  EXPECT_NE(ReadText(dir + "/log1").find("robot 2 restarted"), std::string::npos) << Logs(dir);
  ExpectOptimal(out, Logs(dir));
}

TEST(LcmMultiProcess, RobotThatDiesLeavesTheOthersToFinish) {
  ASAPP_NAMESPACES_OR_SKIP();
  HostNamespace ns;
  ASSERT_TRUE(ns.ok());
  const std::string dir = TempDir(), out = dir + "/out", team = Team();
  const std::string url = "udpm://239.255.76.67:7667?ttl=0";
  auto args = [&](int k) {
    std::vector<std::string> a = SolveArgs(k, url, team, out, {"--rate", "100"});
    a.erase(std::remove(a.begin(), a.end(), std::string("--gather")), a.end());  // nobody to gather from
    *(std::find(a.begin(), a.end(), std::string("--grad-tol")) + 1) = "1e-3";     // frozen neighbour: slow tail
    return a;
  };
  Child r2(ns.name(), args(2), dir + "/log2");
  Child r1(ns.name(), args(1), dir + "/log1");
  Child r0(ns.name(), args(0), dir + "/log0");
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  int status = 0;
  ASSERT_EQ(waitpid(r2.pid(), &status, WNOHANG), 0) << "robot 2 ended before it could be killed";
  r2.Kill();
  EXPECT_EQ(r2.Wait(5.0), 128 + SIGKILL);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(r1.Wait(kRunDeadline), 0) << Logs(dir);
  EXPECT_EQ(r0.Wait(kRunDeadline), 0) << Logs(dir);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(seconds, 30.0) << "the survivors must leave the silent peer out after its timeout";
  for (int k = 0; k < 2; ++k) {
    const nlohmann::json own = ReadJson(out + "/robot_" + std::to_string(k) + ".summary.json");
    ASSERT_TRUE(own.is_object()) << Logs(dir);
    EXPECT_EQ(own.value("termination", ""), "converged") << own.dump(2);
  }
}

TEST(LcmMultiProcess, LoggedRunReplaysIntoADecoder) {
  ASAPP_NAMESPACES_OR_SKIP();
  HostNamespace ns;
  ASSERT_TRUE(ns.ok());
  const std::string dir = TempDir(), out = dir + "/out", team = Team(), log = dir + "/run.lcmlog";
  const std::string url = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304";
  {
    Child logger(ns.name(), {"lcm-logger", "--lcm-url=" + url, "-c", team + "/.*", "-f", log}, dir + "/logger.out");
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    std::vector<std::unique_ptr<Child>> robots;
    for (int k = kRobots - 1; k >= 0; --k)
      robots.push_back(std::make_unique<Child>(ns.name(), SolveArgs(k, url, team, out, {}), dir + "/log" + std::to_string(k)));
    for (auto& r : robots) EXPECT_EQ(r->Wait(kRunDeadline), 0) << Logs(dir);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    kill(logger.pid(), SIGINT);
    logger.Wait(5.0);
  }
  // Count the recorded events (LCM log: sync word, event number, time, channel and data lengths).
  std::ifstream in(log, std::ios::binary);
  ASSERT_TRUE(in) << "lcm-logger wrote no log";
  auto be = [&](int bytes) {
    std::uint64_t v = 0;
    for (int k = 0; k < bytes; ++k) v = (v << 8) | static_cast<std::uint8_t>(in.get());
    return v;
  };
  long events = 0;
  while (in.peek() != EOF) {
    ASSERT_EQ(be(4), 0xEDA1DA01u) << "bad sync word in the log";
    be(8);
    be(8);
    const std::uint64_t channel = be(4), data = be(4);
    in.seekg(static_cast<std::streamoff>(channel + data), std::ios::cur);
    ASSERT_TRUE(in) << "truncated event";
    ++events;
  }
  EXPECT_GT(events, 100);
  const std::string listen = std::string(ASAPP_LCM_LISTEN_PATH);
  auto decode_counts = [&](const std::string& name) {
    const std::string result = ReadText(dir + "/" + name);
    std::pair<long, long> counts{-1, -1};
    EXPECT_EQ(std::sscanf(result.c_str(), "decoded %ld failed %ld", &counts.first, &counts.second), 2) << result;
    return counts;
  };
  // Every logged message decodes: read the log through LCM's file provider (no network, exact).
  {
    Child reader(ns.name(), {listen, "file://" + log + "?speed=0", team, "1.0"}, dir + "/read.out");
    EXPECT_EQ(reader.Wait(30.0), 0);
  }
  const auto [read, read_failed] = decode_counts("read.out");
  EXPECT_EQ(read_failed, 0);
  EXPECT_EQ(read, events) << "every logged message must decode";
  // And the log replays over the network with lcm-logplayer. Replay is UDP multicast: on a loaded
  // machine a few datagrams may be dropped by the kernel, so the count is bounded, not exact.
  Child listener(ns.name(), {listen, url, team, "2.0"}, dir + "/listen.out");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  Child player(ns.name(), {"lcm-logplayer", "--lcm-url=" + url, "-s", "0.5", log}, dir + "/player.out");
  EXPECT_EQ(player.Wait(60.0), 0) << ReadText(dir + "/player.out");
  EXPECT_EQ(listener.Wait(30.0), 0);
  const auto [decoded, failed] = decode_counts("listen.out");
  EXPECT_EQ(failed, 0);
  EXPECT_LE(decoded, events);
  EXPECT_GE(decoded, events * 95 / 100) << "the replay must deliver (nearly) every logged message";
}

}  // namespace
}  // namespace asapp::testing
