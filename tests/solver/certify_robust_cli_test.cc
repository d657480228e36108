// `asapp certify --robust gnc-tls` end to end: outliers.csv flags the planted edges, summary.json
// gains the robust keys, --robust none leaves the outputs as they were, bad flags exit 2.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "asapp/graph/g2o_io.h"
#include "asapp/graph/odometry.h"
#include "asapp/graph/outliers.h"
#include "asapp/solver/tls_weights.h"
#include "solver/solver_test_graphs.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

using testing::Lines;

using testing::ReadText;

using testing::RunCli;

// A noisy 2D survey with 30% of its loop closures replaced, written as g2o into `dir`.
PlantedOutliers WriteCorruptedSurvey(const std::string& dir) {
  PlantedOutliers p = PlantOutliers(testing::CalibratedSurvey2D(60, 10, 21), 0.3, 9);
  WriteG2o(dir + "/corrupted.g2o", p.graph);
  return p;
}

TEST(CertifyRobustCli, WritesOutliersCsvFlaggingThePlantedEdges) {
  const std::string dir = testing::TempDir();
  const PlantedOutliers planted = WriteCorruptedSurvey(dir);
  const auto r = RunCli({"certify", dir + "/corrupted.g2o", "--robust", "gnc-tls", "--out", dir + "/out", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json summary = nlohmann::json::parse(r.out);
  EXPECT_EQ(summary["robust"].get<std::string>(), "gnc-tls");
  EXPECT_EQ(summary["edges_rejected"].get<std::size_t>(), planted.planted.size());
  EXPECT_GT(summary["gnc_stages"].get<int>(), 2);
  std::size_t closures = 0;
  for (bool odometry : OdometryMask(planted.graph)) closures += odometry ? 0 : 1;
  EXPECT_NEAR(summary["gnc_threshold_sq"].get<double>(), DefaultTlsThresholdSq(2, 0.99, closures), 1e-9);
  EXPECT_EQ(summary["gnc_trusted_edges"].get<std::size_t>(), planted.graph.num_measurements() - closures);
  EXPECT_TRUE(summary["certified"].get<bool>());
  EXPECT_EQ(summary["edges"].get<std::size_t>(), planted.graph.num_measurements());
  EXPECT_FALSE(summary["gnc_calibrated"].get<bool>()) << "calibration is opt-in";
  EXPECT_FALSE(summary["gnc_calibration_advised"].get<bool>()) << "the survey's information matches its noise";
  EXPECT_EQ(r.err.find("hint"), std::string::npos) << r.err;
  EXPECT_EQ(summary["gnc_threshold_default_sq"].get<double>(), summary["gnc_threshold_sq"].get<double>());
  EXPECT_EQ(nlohmann::json::parse(ReadText(dir + "/out/summary.json")), summary);

  const std::vector<std::string> lines = Lines(ReadText(dir + "/out/outliers.csv"));
  ASSERT_EQ(lines.size(), planted.graph.num_measurements() + 1);
  EXPECT_EQ(lines[0], "i,j,weight,residual_sq,inlier");
  const std::set<std::size_t> expected(planted.planted.begin(), planted.planted.end());
  for (std::size_t e = 0; e < planted.graph.num_measurements(); ++e) {
    const std::vector<std::string> f = testing::SplitCsvLine(lines[e + 1]);
    ASSERT_EQ(f.size(), 5u) << lines[e + 1];
    const RelativeMeasurement& m = planted.graph.measurements()[e];
    EXPECT_EQ(std::stoull(f[0]), planted.graph.id(m.i));
    EXPECT_EQ(std::stoull(f[1]), planted.graph.id(m.j));
    const double weight = std::stod(f[2]);
    const bool outlier = expected.count(e) == 1;
    EXPECT_EQ(f[4], outlier ? "0" : "1") << "edge " << e;
    EXPECT_EQ(weight < 0.5, outlier) << "edge " << e;
    const double r2 = std::stod(f[3]);
    EXPECT_EQ(r2 > summary["gnc_threshold_sq"].get<double>(), outlier) << "edge " << e << " r2 " << r2;
  }
  // The solution holds every pose.
  EXPECT_EQ(ReadG2oEstimate(dir + "/out/solution.g2o", planted.graph).size(), planted.graph.num_poses());
}

TEST(CertifyRobustCli, NoneLeavesTheOutputsUnchanged) {
  const std::string dir = testing::TempDir();
  WriteCorruptedSurvey(dir);
  const auto plain = RunCli({"certify", dir + "/corrupted.g2o", "--out", dir + "/plain", "--json"});
  const auto none = RunCli({"certify", dir + "/corrupted.g2o", "--robust", "none", "--out", dir + "/none", "--json"});
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  ASSERT_EQ(none.exit_code, 0) << none.err;
  nlohmann::json a = nlohmann::json::parse(plain.out), b = nlohmann::json::parse(none.out);
  EXPECT_FALSE(a.contains("robust"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/none/outliers.csv"));
  EXPECT_EQ(a["files"]["solution.g2o"]["bytes"], b["files"]["solution.g2o"]["bytes"]);
  for (nlohmann::json* j : {&a, &b}) {  // timings and the run id (in solution.g2o too) differ per run
    j->erase("seconds");
    j->erase("stages");
    j->erase("run_id");
    j->erase("files");
  }
  EXPECT_EQ(a, b);
}

TEST(CertifyRobustCli, GivenThresholdIsUsed) {
  const std::string dir = testing::TempDir();
  WriteCorruptedSurvey(dir);
  const auto r = RunCli({"certify", dir + "/corrupted.g2o", "--robust", "gnc-tls", "--gnc-threshold", "30",
                         "--gnc-mu-factor", "2", "--robust-odometry", "--out", dir + "/out", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json summary = nlohmann::json::parse(r.out);
  EXPECT_EQ(summary["gnc_threshold_sq"].get<double>(), 30.0);
  EXPECT_EQ(summary["gnc_trusted_edges"].get<std::size_t>(), 0u);
}

// --gnc-calibrate on the same survey with its weights 10x too cautious: the second run's threshold
// is reported, it is below half the chi-square rule's, and the planted edges are still the rejected ones.
TEST(CertifyRobustCli, CalibrateRunsAgainAtTheCalibratedThreshold) {
  const std::string dir = testing::TempDir();
  const PlantedOutliers planted = PlantOutliers(testing::WithInformationScaled(testing::CalibratedSurvey2D(80, 10, 7), 0.1), 0.2, 2);
  WriteG2o(dir + "/cautious.g2o", planted.graph);
  const auto r = RunCli({"certify", dir + "/cautious.g2o", "--robust", "gnc-tls", "--gnc-calibrate", "--out",
                         dir + "/out", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = nlohmann::json::parse(r.out);
  EXPECT_TRUE(s["gnc_calibrated"].get<bool>());
  EXPECT_EQ(s["gnc_threshold_sq"].get<double>(), s["gnc_calibrated_threshold_sq"].get<double>());
  EXPECT_LT(s["gnc_threshold_sq"].get<double>(), 0.5 * s["gnc_threshold_default_sq"].get<double>());
  EXPECT_EQ(s["edges_rejected"].get<std::size_t>(), planted.planted.size());
  EXPECT_EQ(s["gnc_history"].back()["pass"].get<int>(), 2);
  EXPECT_TRUE(s["gnc_calibration_advised"].get<bool>());
  EXPECT_EQ(r.err.find("hint"), std::string::npos) << "calibrated: nothing to advise";

  // Without the flag the same rule fires as a hint: summary key and one line, the run unchanged.
  const auto h = RunCli({"certify", dir + "/cautious.g2o", "--robust", "gnc-tls", "--out", dir + "/hint", "--json"});
  ASSERT_EQ(h.exit_code, 0) << h.err;
  const nlohmann::json t = nlohmann::json::parse(h.out);
  EXPECT_FALSE(t["gnc_calibrated"].get<bool>());
  EXPECT_TRUE(t["gnc_calibration_advised"].get<bool>());
  EXPECT_EQ(t["gnc_calibrated_threshold_sq"].get<double>(), s["gnc_calibrated_threshold_sq"].get<double>());
  EXPECT_EQ(t["gnc_threshold_sq"].get<double>(), t["gnc_threshold_default_sq"].get<double>());
  EXPECT_NE(h.err.find("hint"), std::string::npos) << h.err;
  EXPECT_NE(h.err.find("--gnc-calibrate"), std::string::npos) << h.err;
}

TEST(CertifyRobustCli, BadValuesExitWithTwo) {
  const std::string dir = testing::TempDir();
  const std::string graph = testing::DataPath("tiny_2d.g2o");
  const std::vector<std::vector<std::string>> bad = {
      {"--robust", "huber"},
      {"--robust", "gnc-tls", "--gnc-threshold", "-1"},
      {"--robust", "gnc-tls", "--gnc-threshold", "0"},
      {"--robust", "gnc-tls", "--gnc-threshold", "nan"},
      {"--robust", "gnc-tls", "--gnc-threshold", "abc"},
      {"--robust", "gnc-tls", "--gnc-mu-factor", "1"},
      {"--robust", "gnc-tls", "--gnc-mu-factor", "0.5"},
      {"--gnc-threshold", "5"},
      {"--robust", "none", "--robust-odometry"},
      {"--gnc-calibrate"},
      {"--robust", "gnc-tls", "--gnc-calibrate", "--gnc-threshold", "5"},
  };
  for (const std::vector<std::string>& flags : bad) {
    std::vector<std::string> args{"certify", graph, "--out", dir + "/o"};
    args.insert(args.end(), flags.begin(), flags.end());
    const auto r = RunCli(args);
    std::string joined;
    for (const std::string& f : flags) joined += f + " ";
    EXPECT_EQ(r.exit_code, 2) << joined << "\n" << r.err;
    EXPECT_FALSE(r.err.empty()) << joined;
  }
}

TEST(CertifyRobustCli, HelpExplainsWhatCertifiedMeans) {
  const auto r = RunCli({"certify", "--help"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--robust"), std::string::npos);
  EXPECT_NE(r.out.find("weighted problem at the final weights"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace asapp
