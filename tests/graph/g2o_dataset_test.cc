// The reader on the public benchmark graphs (ASAPP_DATASETS): dimension, pose and edge counts of
// the benchmark folder's README (ASAPP_DATASETS), including the files without VERTEX lines and with blank lines.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "asapp/graph/g2o_io.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

struct DatasetCounts {
  const char* file;
  int dim;
  std::size_t poses;
  std::size_t edges;
  bool has_vertices;
};

const std::vector<DatasetCounts> kDatasets = {
    {"CSAIL.g2o", 2, 1045, 1172, false},         {"input_INTEL_g2o.g2o", 2, 1228, 1483, true},
    {"intel.g2o", 2, 1728, 2512, true},          {"manhattan.g2o", 2, 3500, 5453, false},
    {"kitti_00.g2o", 2, 4541, 4677, false},      {"city10000.g2o", 2, 10000, 20687, true},
    {"tinyGrid3D.g2o", 3, 9, 11, true},          {"smallGrid3D.g2o", 3, 125, 297, true},
    {"parking-garage.g2o", 3, 1661, 6275, true}, {"sphere2500.g2o", 3, 2500, 4949, true},
};

TEST(ReadG2oDataset, CountsMatchTheDatasetTable) {
  ASAPP_DATASET_DIR_OR_SKIP(dir);
  for (const DatasetCounts& d : kDatasets) {
    SCOPED_TRACE(d.file);
    const std::string path = dir + "/" + d.file;
    ASSERT_TRUE(std::filesystem::exists(path)) << path << " is missing from ASAPP_DATASETS";
    const PoseGraph graph = ReadG2o(path);
    EXPECT_EQ(graph.dim(), d.dim);
    EXPECT_EQ(graph.num_poses(), d.poses);
    EXPECT_EQ(graph.num_measurements(), d.edges);
    EXPECT_EQ(graph.has_initial_estimate(), d.has_vertices);
    EXPECT_EQ(graph.NumConnectedComponents(), 1u);
  }
}

}  // namespace
}  // namespace asapp
