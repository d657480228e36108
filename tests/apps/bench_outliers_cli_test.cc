// `asapp bench outliers` end to end on a small repository graph: the per-run CSV's columns, what
// each method rejects (none nothing; certify-gnc every planted edge), the trajectory scores against
// the outlier-free reference, the summary, the table, the plot, and the refusals of bad flags.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "testing/test_util.h"

namespace asapp {
namespace {

using testing::ReadCsv;
using testing::RunCli;
using testing::TempDir;
using Row = std::map<std::string, std::string>;

const std::vector<std::string> kColumns = {
    "graph",         "poses",          "edges",       "closures",          "robots",           "fraction",
    "seed",          "method",         "status",      "exit_code",         "termination",      "gnc_termination",
    "planted",       "rejected",       "rejected_planted", "precision",    "recall",           "rotation_rmse_deg",
    "translation_rmse_m", "inlier_cost", "reference_f_star", "reference_certified", "inlier_rel_gap", "gnc_stages",
    "total_updates", "wall_s",         "peak_rss_mb", "reference_s"};

/// DIR/graphs holding chain.g2o: `asapp simulate --robots 1 --poses-per-robot 100` (one 3D
/// lawn-mower path, 100 poses, 99 odometry edges, 46 loop closures) with its symbol keys replaced
/// by plain ids 0..99, so that the solve methods split it into --robots blocks and removing
/// closures never disconnects it.
std::string MakeGraphFolder(const std::string& dir) {
  const std::string graphs = dir + "/graphs";
  const auto sim = RunCli({"simulate", "--robots", "1", "--poses-per-robot", "100", "--out", dir + "/sim", "--quiet"});
  EXPECT_EQ(sim.exit_code, 0) << sim.err;
  const std::uint64_t robot_a = static_cast<std::uint64_t>('a') << 56;
  std::ostringstream g2o;
  for (const std::string& line : testing::Lines(testing::ReadText(dir + "/sim/graph.g2o"))) {
    std::istringstream in(line);
    std::string tag, rest;
    std::uint64_t i = 0, j = 0;
    if (!(in >> tag >> i >> j) || tag.rfind("EDGE", 0) != 0) continue;
    std::getline(in, rest);
    g2o << tag << ' ' << i - robot_a << ' ' << j - robot_a << rest << '\n';
  }
  std::filesystem::create_directories(graphs);
  testing::WriteFile(graphs, "chain.g2o", g2o.str());
  return graphs;
}

double Number(const Row& row, const std::string& column) {
  EXPECT_TRUE(row.count(column)) << "no column " << column;
  const std::string v = row.count(column) ? row.at(column) : "";
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  EXPECT_TRUE(!v.empty() && *end == '\0' && std::isfinite(x)) << column << " = '" << v << "'";
  return x;
}

const Row* Find(const std::vector<Row>& rows, const std::string& method, const std::string& fraction) {
  for (const Row& r : rows)
    if (r.at("method") == method && r.at("fraction") == fraction) return &r;
  return nullptr;
}

TEST(BenchOutliersCli, NoneKeepsEverythingAndCertifyGncFindsThePlantedEdges) {
  const std::string dir = TempDir(), graphs = MakeGraphFolder(dir), out = dir + "/out";
  const auto r = RunCli({"bench", "outliers", "--datasets", graphs, "--graphs", "chain,no_such_graph", "--fractions",
                         "0,0.2", "--seeds", "1", "--methods", "none,certify-gnc", "--time-limit", "10", "--out", out});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("skip no_such_graph: no no_such_graph.g2o"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("100 poses, 145 edges, 46 loop closures"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("[4/4] chain_p0.20_s1 certify-gnc"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("| chain | 0.2 | certify-gnc | 1 | ok x1 | 9 |"), std::string::npos) << r.out;

  const std::vector<Row> rows = ReadCsv(out + "/outliers.csv");
  ASSERT_EQ(rows.size(), 4u);
  for (const Row& row : rows) {
    for (const std::string& c : kColumns) EXPECT_TRUE(row.count(c)) << "no column " << c;
    EXPECT_EQ(row.at("graph"), "chain");
    EXPECT_EQ(row.at("poses"), "100");
    EXPECT_EQ(row.at("closures"), "46");
    EXPECT_EQ(row.at("status"), "ok") << row.at("method") << " p=" << row.at("fraction");
    EXPECT_EQ(row.at("reference_certified"), "1");
    EXPECT_GT(Number(row, "peak_rss_mb"), 0.0);
    Number(row, "wall_s");
    Number(row, "inlier_cost");
  }
  const Row* none0 = Find(rows, "none", "0");
  const Row* none2 = Find(rows, "none", "0.2");
  const Row* gnc0 = Find(rows, "certify-gnc", "0");
  const Row* gnc2 = Find(rows, "certify-gnc", "0.2");
  ASSERT_TRUE(none0 && none2 && gnc0 && gnc2);
  EXPECT_EQ(none0->at("robots"), "5");
  EXPECT_EQ(gnc0->at("robots"), "1") << "certify is centralized";

  // Nothing planted: precision and recall undefined (empty); the methods agree with the reference.
  for (const Row* row : {none0, gnc0}) {
    EXPECT_EQ(row->at("planted"), "0");
    EXPECT_EQ(row->at("precision"), "");
    EXPECT_EQ(row->at("recall"), "");
    EXPECT_LT(Number(*row, "translation_rmse_m"), 1e-2) << row->at("method");
    EXPECT_LT(std::abs(Number(*row, "inlier_rel_gap")), 1e-3) << row->at("method");
  }
  EXPECT_EQ(gnc0->at("rejected"), "0") << "a clean graph keeps every edge";

  // round(0.2 * 46) = 9 planted. none keeps them all: recall 0, no precision.
  EXPECT_EQ(none2->at("planted"), "9");
  EXPECT_EQ(none2->at("rejected"), "0");
  EXPECT_EQ(none2->at("precision"), "");
  EXPECT_EQ(Number(*none2, "recall"), 0.0);
  // certify-gnc rejects every planted edge and few others.
  EXPECT_EQ(gnc2->at("planted"), "9");
  EXPECT_EQ(Number(*gnc2, "recall"), 1.0);
  EXPECT_GE(Number(*gnc2, "precision"), 0.8);
  EXPECT_EQ(gnc2->at("gnc_termination"), "converged");
  EXPECT_GT(Number(*gnc2, "gnc_stages"), 1.0);
  // Rejecting the outliers puts its trajectory close to the outlier-free optimum, far closer than none's.
  EXPECT_LT(Number(*gnc2, "inlier_rel_gap"), 0.01);
  EXPECT_LT(Number(*gnc2, "translation_rmse_m"), 0.1 * Number(*none2, "translation_rmse_m"));

  const std::vector<Row> summary = ReadCsv(out + "/outliers_summary.csv");
  ASSERT_EQ(summary.size(), 4u);
  for (const Row& row : summary) EXPECT_EQ(row.at("runs"), "1");
  EXPECT_TRUE(std::filesystem::exists(out + "/outliers.md"));
  testing::ExpectPlotSeries(out + "/outliers.png", {"none", "certify-gnc"});
  EXPECT_FALSE(std::filesystem::exists(out + "/work")) << "temporary graphs and run folders are removed";
}

TEST(BenchOutliersCli, AsyncGncIsRecordedWhetherOrNotSolveSupportsIt) {
  const std::string dir = TempDir(), graphs = MakeGraphFolder(dir), out = dir + "/out";
  const auto r = RunCli({"bench", "outliers", "--datasets", graphs, "--graphs", "chain", "--fractions", "0.2", "--seeds",
                         "1", "--methods", "async-gnc", "--time-limit", "30", "--out", out, "--no-plots"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<Row> rows = ReadCsv(out + "/outliers.csv");
  ASSERT_EQ(rows.size(), 1u);
  const Row& row = rows[0];
  EXPECT_EQ(row.at("planted"), "9");
  if (row.at("status") == "unsupported") {
    // The solve command refused --robust (exit 2): no scores.
    EXPECT_EQ(row.at("exit_code"), "2");
    for (const char* c : {"rejected", "precision", "recall", "translation_rmse_m", "inlier_rel_gap"}) EXPECT_EQ(row.at(c), "") << c;
  } else {
    EXPECT_EQ(row.at("status"), "ok") << r.err;
    Number(row, "recall");
    Number(row, "translation_rmse_m");
  }
}

// The GTSAM peer (scripts/gtsam-gnc-peer.py): scored like the others where python3 has the gtsam
// package, 'unsupported' (the script exits 2 naming the package) where it does not.
TEST(BenchOutliersCli, GtsamPeerIsScoredOrUnsupported) {
  const std::string dir = TempDir(), graphs = MakeGraphFolder(dir), out = dir + "/out";
  const std::string peer = std::string(ASAPP_SOURCE_DIR) + "/scripts/gtsam-gnc-peer.py";
  const auto r = RunCli({"bench", "outliers", "--datasets", graphs, "--graphs", "chain", "--fractions", "0.2", "--seeds",
                         "1", "--methods", "gtsam-gnc", "--gtsam-peer", peer, "--out", out, "--no-plots"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<Row> rows = ReadCsv(out + "/outliers.csv");
  ASSERT_EQ(rows.size(), 1u);
  const Row& row = rows[0];
  EXPECT_EQ(row.at("robots"), "1") << "a centralized peer";
  if (row.at("status") == "unsupported") {
    EXPECT_EQ(row.at("exit_code"), "2");
    EXPECT_EQ(row.at("recall"), "");
  } else {
    EXPECT_EQ(row.at("status"), "ok") << r.err;
    EXPECT_EQ(row.at("planted"), "9");
    EXPECT_GE(Number(row, "recall"), 0.0);
    Number(row, "translation_rmse_m");
  }
  const auto missing = RunCli({"bench", "outliers", "--datasets", graphs, "--graphs", "chain", "--methods", "gtsam-gnc",
                               "--gtsam-peer", dir + "/no_such_peer.py", "--out", out});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("--gtsam-peer"), std::string::npos) << missing.err;
}

TEST(BenchOutliersCli, RefusesBadFlagsAndEmptyFolders) {
  const std::string dir = TempDir(), graphs = MakeGraphFolder(dir), out = dir + "/out";
  const auto method = RunCli({"bench", "outliers", "--datasets", graphs, "--methods", "none,bogus", "--out", out});
  EXPECT_EQ(method.exit_code, 2);
  EXPECT_NE(method.err.find("'bogus'"), std::string::npos) << method.err;
  const auto fraction = RunCli({"bench", "outliers", "--datasets", graphs, "--fractions", "0,1.5", "--out", out});
  EXPECT_EQ(fraction.exit_code, 2);
  EXPECT_NE(fraction.err.find("[0, 1]"), std::string::npos) << fraction.err;
  const auto missing = RunCli({"bench", "outliers", "--datasets", graphs, "--graphs", "CSAIL", "--out", out});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("nothing to run"), std::string::npos) << missing.err;
  EXPECT_FALSE(std::filesystem::exists(out + "/outliers.csv"));
}

}  // namespace
}  // namespace asapp
