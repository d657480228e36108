// `asapp bench fig2|fig3|table1 --quick` and `asapp bench scale` on a tiny graph end to end: exit status, the CSVs' columns and finite
// values, and every PNG holding pixels of each series' colour (checked by scripts/plot_bench.py
// check, run by /usr/bin/python3, which must have matplotlib: scripts/install-deps.sh).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "testing/test_util.h"

namespace asapp {
namespace {

using testing::ReadCsv;
using testing::RunCli;
using testing::TempDir;

void ExpectFinite(const std::map<std::string, std::string>& row, const std::vector<std::string>& columns,
                  const std::string& what) {
  for (const std::string& c : columns) {
    ASSERT_TRUE(row.count(c)) << what << ": no column " << c;
    char* end = nullptr;
    const double v = std::strtod(row.at(c).c_str(), &end);
    EXPECT_TRUE(!row.at(c).empty() && *end == '\0' && std::isfinite(v)) << what << ": " << c << " = '" << row.at(c) << "'";
  }
}

const std::vector<std::string> kTraceColumns = {"time_s", "updates", "lifted_cost", "gradnorm", "lifted_gap"};

void CheckTraces(const std::string& path, std::size_t expected_runs) {
  const auto rows = ReadCsv(path);
  std::set<std::string> runs;
  for (const auto& r : rows) {
    runs.insert(r.at("run"));
    ExpectFinite(r, kTraceColumns, path);
  }
  EXPECT_EQ(runs.size(), expected_runs) << path;
}

TEST(BenchCli, Fig2QuickWritesTablesAndPlots) {
  const std::string out = TempDir() + "/fig2";
  const auto r = RunCli({"bench", "fig2", "--quick", "--out", out});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("ordering at t = 3 s"), std::string::npos) << r.out;
  CheckTraces(out + "/traces.csv", 7);
  const auto summary = ReadCsv(out + "/summary.csv");
  ASSERT_EQ(summary.size(), 7u * 3u);  // runs x reporting times
  std::set<std::string> names;
  for (const auto& row : summary) {
    names.insert(row.at("run"));
    ExpectFinite(row, {"time_s", "lifted_gap", "gradnorm", "final_gap", "final_gradnorm", "updates", "wall_s"}, "summary.csv");
  }
  for (const char* n : {"asapp", "asapp-precond", "rtr-1Hz", "rtr-10Hz", "rtr-100Hz", "jacobi", "rbcd"})
    EXPECT_TRUE(names.count(n)) << n;
  testing::ExpectPlotSeries(out + "/fig2.png");
  testing::ExpectPlotSeries(out + "/fig2_map.png");
}

TEST(BenchCli, Fig3QuickSweepsCommPeriods) {
  const std::string out = TempDir() + "/fig3";
  const auto r = RunCli({"bench", "fig3", "--quick", "--out", out});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  CheckTraces(out + "/traces.csv", 4);  // two comm-periods, jacobi, rbcd
  testing::ExpectPlotSeries(out + "/fig3.png");
}

TEST(BenchCli, Table1QuickOnCsail) {
  ASAPP_DATASET_DIR_OR_SKIP(datasets);
  const std::string out = TempDir() + "/table1";
  const auto r = RunCli({"bench", "table1", "--quick", "--datasets", datasets, "--out", out});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("| CSAIL (2D) | paper |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("628.7"), std::string::npos) << "the paper's numbers next to ours";
  const auto rows = ReadCsv(out + "/table1.csv");
  ASSERT_EQ(rows.size(), 5u);  // paper, best, jacobi, rbcd, certify
  for (const auto& row : rows) {
    EXPECT_EQ(row.at("dataset"), "csail");
    EXPECT_EQ(row.at("poses"), "1045");
    if (row.at("setting") == "certify") continue;
    ExpectFinite(row, {"initial_gap", "final_gap", "lifted_gap", "gradnorm", "rotation_rmse_deg", "translation_rmse_m",
                       "rate_hz", "init_messages", "run_wall_s"},
                 "table1.csv " + row.at("setting"));
    EXPECT_LT(std::stod(row.at("lifted_gap")), std::stod(row.at("initial_gap"))) << row.at("setting");
  }
  CheckTraces(out + "/csail_traces.csv", 4);  // paper (spanning tree), best (chordal), jacobi, rbcd
  testing::ExpectPlotSeries(out + "/csail.png");
  testing::ExpectPlotSeries(out + "/csail_map.png");
}

TEST(BenchCli, Table1WithoutDatasetsNamesTheVariable) {
  const char* saved = std::getenv("ASAPP_DATASETS");
  const std::string keep = saved ? saved : "";
  ::unsetenv("ASAPP_DATASETS");
  const auto r = RunCli({"bench", "table1", "--quick", "--out", TempDir() + "/none"});
  if (saved) ::setenv("ASAPP_DATASETS", keep.c_str(), 1);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("ASAPP_DATASETS"), std::string::npos) << r.err;
}

/// Empty or a finite number.
void ExpectNumberOrEmpty(const std::map<std::string, std::string>& row, const std::string& column) {
  ASSERT_TRUE(row.count(column)) << "no column " << column;
  const std::string& v = row.at(column);
  if (v.empty()) return;
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  EXPECT_TRUE(*end == '\0' && std::isfinite(x)) << column << " = '" << v << "'";
}

TEST(BenchCli, ScaleOnATinyGraph) {
  // A folder holding one repository graph and a README.md table with its f* (from `asapp certify`).
  const std::string dir = TempDir(), graphs = dir + "/graphs", out = dir + "/out";
  std::filesystem::create_directories(graphs);
  std::filesystem::copy_file(testing::DataPath("tiny_2d.g2o"), graphs + "/tiny_2d.g2o");
  const auto certify = RunCli({"certify", graphs + "/tiny_2d.g2o", "--out", dir + "/certify", "--json", "--quiet"});
  ASSERT_EQ(certify.exit_code, 0) << certify.err;
  const double f_star = nlohmann::json::parse(certify.out).at("f_star").get<double>();
  char f_text[64];
  std::snprintf(f_text, sizeof(f_text), "%.17g", f_star);
  testing::WriteFile(graphs, "README.md",
                     "| file | d | poses | edges | f* (certified) |\n|---|---|---|---|---|\n| tiny_2d.g2o | 2 | 12 | 14 | " +
                         std::to_string(f_star) + " |\n");
  // Sim teams of 4 are skipped (12 poses: fewer than 4 per robot); sim 2 runs.
  const auto r = RunCli({"bench", "scale", "--datasets", graphs, "--out", out, "--robots", "2,3", "--sim-robots", "2,4",
                         "--runs", "1", "--time-limit", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("skip tiny_2d sim 4 robots: fewer than 4 poses per robot"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("[3/3] tiny_2d sim 2 robots run 1: "), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("| tiny_2d | 12 |"), std::string::npos) << r.out;
  const auto rows = ReadCsv(out + "/scale.csv");
  ASSERT_EQ(rows.size(), 3u);
  const std::vector<std::pair<std::string, std::string>> expected = {{"threads", "2"}, {"threads", "3"}, {"sim", "2"}};
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const auto& row = rows[k];
    EXPECT_EQ(row.at("graph"), "tiny_2d");
    EXPECT_EQ(row.at("poses"), "12");
    EXPECT_EQ(row.at("transport"), expected[k].first);
    EXPECT_EQ(row.at("robots"), expected[k].second);
    EXPECT_EQ(row.at("run"), "1");
    EXPECT_EQ(row.at("exit_code"), "0") << row.at("termination");
    for (const char* c : {"time_1e-1_s", "time_1e-2_s", "time_1e-3_s", "rel_gap", "init_s"}) ExpectNumberOrEmpty(row, c);
    ExpectFinite(row, {"f_star", "rel_gap", "final_gradnorm", "total_updates", "refine_tcg", "messages_per_robot", "bytes_per_robot",
                       "init_s", "wall_s", "peak_rss_mb"},
                 "scale.csv");
    EXPECT_GT(std::stod(row.at("peak_rss_mb")), 0.0);
    // Work was done: asynchronous updates, or tCG rounds of the team refinement (threads).
    EXPECT_GT(std::stod(row.at("total_updates")) + std::stod(row.at("refine_tcg")), 0.0);
    EXPECT_LT(std::abs(std::stod(row.at("rel_gap"))), 1e-3) << "the tiny graph is solved in 2 s";
    // The refined threads runs reach the target (gradnorm 1e-2 with lifted gap 1e-5 f*), not
    // before gradnorm 1e-2.
    ExpectNumberOrEmpty(row, "time_target_s");
    if (row.at("transport") == "threads") {
      ExpectFinite(row, {"time_target_s", "time_1e-2_s"}, "scale.csv");
      EXPECT_GE(std::stod(row.at("time_target_s")), std::stod(row.at("time_1e-2_s")));
    }
  }
  const auto summary = ReadCsv(out + "/scale_summary.csv");
  ASSERT_EQ(summary.size(), 3u);
  for (const auto& row : summary) {
    EXPECT_EQ(row.at("runs"), "1");
    ExpectNumberOrEmpty(row, "time_1e-2_s");
    ExpectFinite(row, {"peak_rss_mb", "messages_per_robot"}, "scale_summary.csv");
  }
  EXPECT_TRUE(std::filesystem::exists(out + "/scale.md"));
  EXPECT_TRUE(std::filesystem::exists(out + "/scale.png")) << r.err;
  // --sim-refine: the sim team refines in rounds (tCG iterations counted, no updates needed).
  const auto sim = RunCli({"bench", "scale", "--datasets", graphs, "--out", out + "-sim", "--robots", "2", "--sim-robots",
                           "2", "--sim-refine", "--runs", "1", "--time-limit", "2", "--no-plots"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const auto sim_rows = ReadCsv(out + "-sim/scale.csv");
  ASSERT_EQ(sim_rows.size(), 2u);
  EXPECT_EQ(sim_rows[1].at("transport"), "sim");
  EXPECT_GT(std::stod(sim_rows[1].at("refine_tcg")), 0.0) << "the sim run refined in rounds";
  EXPECT_LT(std::abs(std::stod(sim_rows[1].at("rel_gap"))), 1e-3);
  EXPECT_NE(sim.out.find("with --refine rtr"), std::string::npos) << sim.out;
}

TEST(BenchCli, ScaleRejectsAMissingOrEmptyFolder) {
  const std::string dir = TempDir();
  const auto missing = RunCli({"bench", "scale", "--datasets", dir + "/no-such-dir", "--out", dir + "/out"});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("no-such-dir"), std::string::npos) << missing.err;
  EXPECT_NE(missing.err.find("is not a directory"), std::string::npos) << missing.err;
  const auto empty = RunCli({"bench", "scale", "--datasets", dir, "--out", dir + "/out"});
  EXPECT_EQ(empty.exit_code, 2);
  EXPECT_NE(empty.err.find("no *.g2o graphs"), std::string::npos) << empty.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/out/scale.csv"));
}

}  // namespace
}  // namespace asapp
