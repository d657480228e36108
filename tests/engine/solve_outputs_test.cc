// The outputs of `asapp solve` and `asapp certify` are committed as one set (docs/INTERFACES.md
// "Outputs as one set"): summary.json, written last, names the run and lists every file of the
// set with its size and FNV-1a hash; a rerun into the same directory replaces the whole set and
// removes the companions it no longer writes.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "testing/test_util.h"

namespace asapp {
namespace {

namespace fs = std::filesystem;

/// 64-bit FNV-1a, as 16 hex digits (written here again so the test checks the tool's).
std::string Fnv1a64(const std::string& bytes) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : bytes) h = (h ^ c) * 0x100000001b3ull;
  char hex[17];
  std::snprintf(hex, sizeof(hex), "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

/// Every name in `dir`.
std::set<std::string> Entries(const std::string& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

/// Checks that DIR/summary.json commits exactly the other files of DIR; returns the summary.
nlohmann::json ExpectCommittedSet(const std::string& dir, const std::set<std::string>& expected_files) {
  const nlohmann::json s = nlohmann::json::parse(testing::ReadText(dir + "/summary.json"));
  EXPECT_TRUE(s.contains("run_id") && s["run_id"].is_string() && !s["run_id"].get<std::string>().empty());
  EXPECT_TRUE(s.contains("files") && s["files"].is_object());
  if (!s.contains("files") || !s.contains("run_id")) return s;
  std::set<std::string> listed;
  for (const auto& [name, entry] : s["files"].items()) {
    listed.insert(name);
    const std::string text = testing::ReadText(dir + "/" + name);
    EXPECT_EQ(entry["bytes"].get<std::size_t>(), text.size()) << name;
    EXPECT_EQ(entry["fnv1a64"].get<std::string>(), Fnv1a64(text)) << name;
  }
  EXPECT_EQ(listed, expected_files);
  std::set<std::string> on_disk = Entries(dir);
  on_disk.erase("summary.json");
  EXPECT_EQ(on_disk, listed) << "every file in DIR is the set's (no staging left, no stale companion)";
  const std::string g2o = testing::ReadText(dir + "/solution.g2o");
  EXPECT_EQ(g2o.rfind("# asapp run_id " + s["run_id"].get<std::string>() + "\n", 0), 0u)
      << "solution.g2o names its run on its first line";
  return s;
}

TEST(SolveOutputs, SummaryListsEveryFileAndARerunReplacesTheWholeSet) {
  const std::string out = testing::TempDir() + "/out";
  const std::string graph = testing::DataPath("tiny_2d.g2o");
  const testing::CommandResult first = testing::RunCli(
      {"solve", graph, "--robots", "3", "--robust", "gnc-tls", "--time-limit", "20", "--out", out, "--quiet"});
  ASSERT_EQ(first.exit_code, 0) << first.err;
  const nlohmann::json s1 = ExpectCommittedSet(
      out, {"solution.g2o", "robot_0.tum", "robot_1.tum", "robot_2.tum", "trace.csv", "outliers.csv"});
  // The solution reads back (the comment line is skipped).
  const testing::CommandResult eval = testing::RunCli({"eval", graph, out + "/solution.g2o", "--json"});
  EXPECT_EQ(eval.exit_code, 0) << eval.err;

  // Fewer robots, no outlier rejection: robot_2.tum and outliers.csv belong to the old set.
  const testing::CommandResult second =
      testing::RunCli({"solve", graph, "--robots", "2", "--time-limit", "20", "--out", out, "--quiet"});
  ASSERT_EQ(second.exit_code, 0) << second.err;
  const nlohmann::json s2 = ExpectCommittedSet(out, {"solution.g2o", "robot_0.tum", "robot_1.tum", "trace.csv"});
  EXPECT_NE(s1["run_id"], s2["run_id"]);
}

TEST(SolveOutputs, AFileTheSummaryDoesNotListIsKeptButNotClaimed) {
  // Files the user put there are not the tool's to remove.
  const std::string out = testing::TempDir() + "/out";
  fs::create_directories(out);
  testing::WriteFile(out, "notes.txt", "mine\n");
  const testing::CommandResult r = testing::RunCli(
      {"solve", testing::DataPath("tiny_2d.g2o"), "--robots", "2", "--time-limit", "20", "--out", out, "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(testing::ReadText(out + "/notes.txt"), "mine\n");
  const nlohmann::json s = nlohmann::json::parse(testing::ReadText(out + "/summary.json"));
  EXPECT_FALSE(s["files"].contains("notes.txt"));
  EXPECT_TRUE(s["files"].contains("solution.g2o"));
}

TEST(CertifyOutputs, SummaryListsTheSolution) {
  const std::string out = testing::TempDir() + "/out";
  const testing::CommandResult r =
      testing::RunCli({"certify", testing::DataPath("tiny_2d.g2o"), "--out", out, "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ExpectCommittedSet(out, {"solution.g2o"});
}

}  // namespace
}  // namespace asapp
