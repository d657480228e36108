// `asapp certify` end to end: exit codes, the keys of summary.json, the written solution, and how a
// result that is not certified is reported.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "asapp/graph/g2o_io.h"
#include "asapp/problem/evaluation.h"
#include "solver/solver_test_graphs.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

using testing::RunCli;

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return nlohmann::json::parse(ss.str());
}

TEST(CertifyCli, WritesSolutionAndSummaryWithTheInterfaceKeys) {
  const std::string out = testing::TempDir() + "/out";
  const auto r = RunCli({"certify", testing::DataPath("tiny_3d.g2o"), "--out", out, "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json printed = nlohmann::json::parse(r.out);
  const nlohmann::json summary = ReadJson(out + "/summary.json");
  EXPECT_EQ(printed, summary);
  for (const char* key : {"f_star", "certified", "lambda_min", "final_rank", "suboptimality_bound", "seconds", "stages"})
    EXPECT_TRUE(summary.contains(key)) << key;
  for (const char* stage : {"parse", "build", "init", "optimise", "verify", "round"})
    EXPECT_TRUE(summary["stages"].contains(stage)) << stage;
  EXPECT_TRUE(summary["certified"].get<bool>());
  EXPECT_EQ(summary["final_rank"].get<int>(), 5);
  EXPECT_GE(summary["lambda_min"].get<double>(), -summary["eta"].get<double>());
  // The solution file holds every pose, and its cost is f*.
  const PoseGraph graph = ReadG2o(testing::DataPath("tiny_3d.g2o"));
  const Poses solution = ReadG2oEstimate(out + "/solution.g2o", graph);
  testing::ExpectRelativeClose(MleCost(graph, solution), summary["f_star"].get<double>(), 1e-9, "solution cost");
}

TEST(CertifyCli, PrintsAReportWithoutJson) {
  const std::string out = testing::TempDir() + "/out";
  const auto r = RunCli({"certify", testing::DataPath("tiny_2d.g2o"), "--out", out, "--rank", "3", "--max-rank", "4"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("certified global optimum"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("suboptimality bound"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(out + "/solution.g2o"));
}

TEST(CertifyCli, ReportsANonCertifiedResultAsSuch) {
  const std::string dir = testing::TempDir();
  const testing::TwistedRing ring = testing::MakeTwistedRing(20, 7);
  WriteG2o(dir + "/ring.g2o", ring.graph);
  WriteG2o(dir + "/twisted.g2o", ring.graph, ring.twisted_start);
  const auto r = RunCli({"certify", dir + "/ring.g2o", "--initial", dir + "/twisted.g2o", "--rank", "2", "--max-rank",
                         "2", "--out", dir + "/out", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json summary = nlohmann::json::parse(r.out);
  EXPECT_FALSE(summary["certified"].get<bool>());
  EXPECT_TRUE(summary["f_star"].is_null());
  EXPECT_TRUE(summary["suboptimality_bound"].is_null());
  EXPECT_EQ(summary["termination"].get<std::string>(), "max_rank_reached");
  EXPECT_LT(summary["lambda_min"].get<double>(), -summary["eta"].get<double>());
  EXPECT_NE(r.err.find("NOT certified"), std::string::npos) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir + "/out/solution.g2o"));
  // The same start climbs and certifies when the staircase may.
  const auto climbed = RunCli({"certify", dir + "/ring.g2o", "--initial", dir + "/twisted.g2o", "--rank", "2",
                               "--out", dir + "/out2", "--json"});
  ASSERT_EQ(climbed.exit_code, 0) << climbed.err;
  const nlohmann::json ok = nlohmann::json::parse(climbed.out);
  EXPECT_TRUE(ok["certified"].get<bool>());
  EXPECT_GT(ok["final_rank"].get<int>(), 2);
}

TEST(CertifyCli, BadInputExitsWithTwo) {
  const std::string dir = testing::TempDir();
  const std::string bad = testing::WriteFile(dir, "bad.g2o", "EDGE_SE2 0 1 1 0 0 1 0 0 1 0\n");
  const auto parse = RunCli({"certify", bad, "--out", dir + "/out"});
  EXPECT_EQ(parse.exit_code, 2);
  EXPECT_NE(parse.err.find("bad.g2o:1:"), std::string::npos) << parse.err;
  EXPECT_EQ(RunCli({"certify", dir + "/missing.g2o"}).exit_code, 2);
  const auto low_rank = RunCli({"certify", testing::DataPath("tiny_3d.g2o"), "--rank", "2", "--out", dir + "/o"});
  EXPECT_EQ(low_rank.exit_code, 2);
  EXPECT_NE(low_rank.err.find("below d"), std::string::npos) << low_rank.err;
  EXPECT_EQ(RunCli({"certify", testing::DataPath("tiny_3d.g2o"), "--rank", "6", "--max-rank", "5", "--out", dir + "/o"})
                .exit_code,
            2);
  EXPECT_EQ(RunCli({"certify", testing::DataPath("tiny_3d.g2o"), "--eta-rel", "0", "--out", dir + "/o"}).exit_code, 2);
}

TEST(CertifyCli, HelpHasAnExample) {
  const auto r = RunCli({"certify", "--help"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("Example"), std::string::npos);
}

}  // namespace
}  // namespace asapp
