// `asapp eval` on the public benchmark graphs (ASAPP_DATASETS): pinned pose and edge counts for
// the graphs with VERTEX lines, a clear exit-2 message for those without an estimate.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "testing/test_util.h"

namespace asapp {
namespace {

using ::asapp::testing::CommandResult;
using ::asapp::testing::RunCli;
using ::testing::HasSubstr;

constexpr int kExitOk = 0;
constexpr int kExitBadInput = 2;

struct DatasetCounts {
  const char* file;
  int poses;
  int edges;
  bool has_vertices;  // whether the file carries an estimate (VERTEX lines)
};

// Counts from the benchmark folder's README (ASAPP_DATASETS).
const std::vector<DatasetCounts> kDatasets = {
    {"CSAIL.g2o", 1045, 1172, false},          {"input_INTEL_g2o.g2o", 1228, 1483, true},
    {"intel.g2o", 1728, 2512, true},           {"manhattan.g2o", 3500, 5453, false},
    {"kitti_00.g2o", 4541, 4677, false},       {"city10000.g2o", 10000, 20687, true},
    {"tinyGrid3D.g2o", 9, 11, true},           {"smallGrid3D.g2o", 125, 297, true},
    {"parking-garage.g2o", 1661, 6275, true},  {"sphere2500.g2o", 2500, 4949, true},
};

std::string Describe(const CommandResult& r) {
  return "exit " + std::to_string(r.exit_code) + "\nstdout:\n" + r.out + "\nstderr:\n" + r.err;
}

TEST(EvalDataset, GraphsWithVerticesEvaluateWithPinnedCounts) {
  ASAPP_DATASET_DIR_OR_SKIP(dir);
  for (const DatasetCounts& d : kDatasets) {
    if (!d.has_vertices) continue;
    SCOPED_TRACE(d.file);
    const std::string path = dir + "/" + d.file;
    ASSERT_TRUE(std::filesystem::exists(path)) << path << " is missing from ASAPP_DATASETS";
    const CommandResult r = RunCli({"eval", path, path, "--json"});
    ASSERT_EQ(r.exit_code, kExitOk) << Describe(r);
    nlohmann::json j;
    ASSERT_NO_THROW(j = nlohmann::json::parse(r.out)) << r.out;
    EXPECT_EQ(j.value("poses", -1), d.poses);
    EXPECT_EQ(j.value("edges", -1), d.edges);
    ASSERT_TRUE(j["cost"].is_number()) << r.out;
    EXPECT_GT(j["cost"].get<double>(), 0.0);
    EXPECT_TRUE(j["gradnorm"].is_number()) << r.out;
  }
}

TEST(EvalDataset, GraphsWithoutVerticesExitTwoAboutTheEstimate) {
  ASAPP_DATASET_DIR_OR_SKIP(dir);
  for (const DatasetCounts& d : kDatasets) {
    if (d.has_vertices) continue;
    SCOPED_TRACE(d.file);
    const std::string path = dir + "/" + d.file;
    ASSERT_TRUE(std::filesystem::exists(path)) << path << " is missing from ASAPP_DATASETS";
    const CommandResult r = RunCli({"eval", path, path});
    EXPECT_EQ(r.exit_code, kExitBadInput) << Describe(r);
    EXPECT_THAT(r.err, HasSubstr(path + ":")) << Describe(r);
    EXPECT_THAT(r.err, HasSubstr("expected VERTEX lines with an estimate of every pose")) << Describe(r);
  }
}

}  // namespace
}  // namespace asapp
