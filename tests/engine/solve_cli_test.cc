// `asapp solve` refuses bad flags and impossible set-ups with exit code 2 and a message that names
// the cause (docs/INTERFACES.md "Exit codes"), before writing anything.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "testing/test_util.h"

namespace asapp {
namespace {

constexpr int kExitBadInput = 2;

struct BadCase {
  std::string name;
  std::vector<std::string> flags;  // after `solve GRAPH`
  std::string graph;               // under data/
  std::vector<std::string> expect_in_message;  // each must appear in stderr
};

class SolveCliRejects : public ::testing::TestWithParam<BadCase> {};

TEST_P(SolveCliRejects, ExitsTwoNamingTheCause) {
  const BadCase& c = GetParam();
  const std::string out = testing::TempDir() + "/out";
  std::vector<std::string> args = {"solve", testing::DataPath(c.graph), "--out", out};
  args.insert(args.end(), c.flags.begin(), c.flags.end());
  // Should a case be accepted by mistake, keep the run short.
  if (std::find(c.flags.begin(), c.flags.end(), "--time-limit") == c.flags.end()) {
    args.push_back("--time-limit");
    args.push_back("0.2");
  }
  const testing::CommandResult r = testing::RunCli(args);
  EXPECT_EQ(r.exit_code, kExitBadInput) << "stderr: " << r.err;
  for (const std::string& word : c.expect_in_message) EXPECT_NE(r.err.find(word), std::string::npos) << "missing '" << word << "' in: " << r.err;
  EXPECT_FALSE(std::filesystem::exists(out + "/summary.json")) << "a rejected run wrote results";
}

INSTANTIATE_TEST_SUITE_P(
    BadFlags, SolveCliRejects,
    ::testing::Values(
        BadCase{"UnknownTransport", {"--transport", "carrier-pigeon"}, "tiny_2d.g2o", {"--transport", "carrier-pigeon"}},
        BadCase{"NegativeStep", {"--step=-1"}, "tiny_2d.g2o", {"--step", "-1"}},
        BadCase{"NegativeStepSeparateArgument", {"--step", "-1"}, "tiny_2d.g2o", {"--step"}},
        BadCase{"ZeroStep", {"--step", "0"}, "tiny_2d.g2o", {"--step", "0"}},
        BadCase{"NonNumericStep", {"--step", "big"}, "tiny_2d.g2o", {"--step", "big"}},
        BadCase{"RateZeroInSimulation", {"--transport", "sim", "--rate", "0"}, "tiny_2d.g2o", {"--rate", "sim"}},
        BadCase{"MoreRobotsThanPoses", {"--robots", "13"}, "tiny_2d.g2o", {"13", "12 poses"}},
        BadCase{"RobotsMismatchSymbolKeys", {"--robots", "2"}, "sim3_small/graph.g2o", {"--robots 3", "symbol keys", "'2'"}},
        BadCase{"ZeroRobots", {"--robots", "0"}, "tiny_2d.g2o", {"robot"}},
        BadCase{"UnknownInit", {"--init", "guess"}, "tiny_2d.g2o", {"--init", "guess"}},
        BadCase{"UnknownAccel", {"--accel", "warp"}, "tiny_2d.g2o", {"--accel", "warp"}},
        BadCase{"MomentumWithoutSafeguard", {"--accel", "momentum", "--no-safeguard"}, "tiny_2d.g2o",
                {"--accel momentum", "--no-safeguard"}},
        BadCase{"UnknownChordalSolver", {"--chordal-solver", "lu"}, "tiny_2d.g2o", {"--chordal-solver", "lu"}},
        BadCase{"KrylovOverLcm", {"--transport", "lcm", "--robot", "0", "--robots", "2", "--lcm-url", "memq://",
                                  "--chordal-solver", "krylov"},
                "tiny_2d.g2o", {"--chordal-solver krylov", "lcm uses jacobi"}},
        BadCase{"MpiNotAvailable", {"--transport", "mpi"}, "tiny_2d.g2o", {"mpi"}},
        BadCase{"LcmWithoutRobot", {"--transport", "lcm", "--lcm-url", "memq://"}, "tiny_2d.g2o", {"--transport lcm", "--robot"}},
        BadCase{"LcmBadDropRate", {"--transport", "lcm", "--robot", "0", "--robots", "2", "--lcm-url", "memq://", "--drop-rate", "1.5"},
                "tiny_2d.g2o", {"--drop-rate"}},
        BadCase{"LcmBadTeam", {"--transport", "lcm", "--robot", "0", "--robots", "2", "--lcm-url", "memq://", "--team", "a b"}, "tiny_2d.g2o",
                {"--team"}},
        BadCase{"RobotFlagWithoutLcm", {"--robot", "1"}, "tiny_2d.g2o", {"--robot", "lcm"}},
        BadCase{"RankBelowDimension", {"--rank", "2"}, "tiny_3d.g2o", {"--rank", "3"}},
        BadCase{"NegativeCommPeriod", {"--comm-period=-0.1"}, "tiny_2d.g2o", {"--comm-period"}},
        BadCase{"NegativeLatency", {"--latency=-1"}, "tiny_2d.g2o", {"--latency"}},
        BadCase{"ZeroTimeLimit", {"--time-limit", "0"}, "tiny_2d.g2o", {"--time-limit"}},
        BadCase{"ZeroTracePeriod", {"--trace-period", "0"}, "tiny_2d.g2o", {"--trace-period"}},
        BadCase{"UnknownRobust", {"--robust", "huber"}, "tiny_2d.g2o", {"--robust", "huber"}},
        BadCase{"GncFlagWithoutRobust", {"--gnc-threshold", "5"}, "tiny_2d.g2o", {"--gnc-threshold", "--robust gnc-tls"}},
        BadCase{"ZeroGncThreshold", {"--robust", "gnc-tls", "--gnc-threshold", "0"}, "tiny_2d.g2o", {"--gnc-threshold"}},
        BadCase{"GncMuFactorOne", {"--robust", "gnc-tls", "--gnc-mu-factor", "1"}, "tiny_2d.g2o", {"mu_factor"}},
        BadCase{"GncStagesWithoutRobust", {"--gnc-stages", "rounds"}, "tiny_2d.g2o", {"--gnc-stages", "--robust gnc-tls"}},
        BadCase{"UnknownGncStages", {"--robust", "gnc-tls", "--gnc-stages", "round"}, "tiny_2d.g2o", {"--gnc-stages", "round"}},
        BadCase{"GncStagesRoundsOnLcmWithoutRounds",
                {"--robust", "gnc-tls", "--gnc-stages", "rounds", "--transport", "lcm", "--robot", "0", "--refine", "none"},
                "tiny_2d.g2o",
                {"--gnc-stages rounds", "threads"}},
        BadCase{"TooManyCoarseLevels", {"--refine-coarse", "65"}, "tiny_2d.g2o", {"--refine-coarse", "0..64", "65"}},
        BadCase{"NegativeCoarseLevels", {"--refine-coarse=-1"}, "tiny_2d.g2o", {"--refine-coarse", "-1"}}),
    [](const ::testing::TestParamInfo<BadCase>& info) { return info.param.name; });

TEST(SolveCli, MissingGraphFileIsBadInput) {
  const testing::CommandResult r = testing::RunCli({"solve", testing::DataPath("no_such_graph.g2o"), "--robots", "2"});
  EXPECT_EQ(r.exit_code, kExitBadInput);
  EXPECT_NE(r.err.find("no_such_graph.g2o"), std::string::npos) << r.err;
}

TEST(SolveCli, RobustRunWritesEveryEdgesWeight) {
  const std::string out = testing::TempDir() + "/robust";
  const testing::CommandResult r = testing::RunCli(
      {"solve", testing::DataPath("tiny_2d.g2o"), "--robots", "2", "--robust", "gnc-tls", "--time-limit", "20", "--out", out});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("gnc stage 0"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("weighted: cost"), std::string::npos) << "progress in rounds shows the weighted problem: " << r.err;
  const std::vector<std::string> rows = testing::Lines(testing::ReadText(out + "/outliers.csv"));
  const std::vector<std::string> edges = testing::Lines(testing::ReadText(testing::DataPath("tiny_2d.g2o")));
  const auto count = std::count_if(edges.begin(), edges.end(), [](const std::string& l) { return l.rfind("EDGE", 0) == 0; });
  ASSERT_FALSE(rows.empty());
  EXPECT_EQ(rows.front(), "i,j,owner,weight,residual_sq,inlier");
  EXPECT_EQ(static_cast<long>(rows.size()) - 1, count) << "one row per input edge";
  const std::string summary = testing::ReadText(out + "/summary.json");
  for (const char* key : {"\"robust\": \"gnc-tls\"", "\"edges_rejected\"", "\"gnc_stages\"", "\"gnc_threshold_sq\"",
                          "\"gnc_settled\": true", "\"gnc_shared_weight_mismatches\": 0", "\"gnc_stages_in\": \"rounds\"",
                          "\"gnc_passes\"", "\"gnc_reweighs\""})
    EXPECT_NE(summary.find(key), std::string::npos) << key << " missing in " << summary;
}

TEST(SolveCli, HelpShowsAnExample) {
  const testing::CommandResult r = testing::RunCli({"solve", "--help"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("asapp solve"), std::string::npos);
  EXPECT_NE(r.out.find("--comm-period"), std::string::npos);
}

}  // namespace
}  // namespace asapp
