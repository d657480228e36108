// The benchmark graphs of ASAPP_DATASETS (label `dataset`): every one is certified, its f* agrees
// with the benchmark folder's README (ASAPP_DATASETS) and with the tests' own evaluation of the written solution.
#include <gtest/gtest.h>

#include <cmath>

#include "asapp/graph/g2o_io.h"
#include "asapp/solver/certifying_solver.h"
#include "testing/reference_cost.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

// README f* values are given to 6 decimals, so they carry up to 5e-7 of rounding on top of the
// 1e-6 relative target. (parking-garage: the certified optimum is 1.2625244, 1.2e-6 relative
// below the README's 1.262526, which is SE-Sync's value at its looser default tolerances.)
constexpr double kReadmeRelativeTolerance = 1e-6;
constexpr double kReadmeRounding = 5e-7;
constexpr double kOwnEvaluationTolerance = 1e-9;  // relative: f* vs the reference evaluation

struct DatasetCase {
  const char* file;
  std::size_t poses, edges;
  double f_star;  // README.md
};

const DatasetCase kCases[] = {
    {"CSAIL.g2o", 1045, 1172, 31.703716},          {"input_INTEL_g2o.g2o", 1228, 1483, 393.652541},
    {"intel.g2o", 1728, 2512, 52.348228},          {"manhattan.g2o", 3500, 5453, 6431.391390},
    {"kitti_00.g2o", 4541, 4677, 125.693515},      {"city10000.g2o", 10000, 20687, 638.624622},
    {"tinyGrid3D.g2o", 9, 11, 18.519366},          {"smallGrid3D.g2o", 125, 297, 1025.398056},
    {"parking-garage.g2o", 1661, 6275, 1.262526},  {"sphere2500.g2o", 2500, 4949, 1687.005822},
};

class CertifyDataset : public ::testing::TestWithParam<DatasetCase> {};

TEST_P(CertifyDataset, CertifiesTheReadmeOptimum) {
  ASAPP_DATASET_DIR_OR_SKIP(dir);
  const DatasetCase& c = GetParam();
  const std::string path = dir + "/" + c.file;
  const PoseGraph graph = ReadG2o(path);
  EXPECT_EQ(graph.num_poses(), c.poses);
  EXPECT_EQ(graph.num_measurements(), c.edges);
  const CertifySummary s = SolveCertified(graph, CertifyOptions{});
  ASSERT_TRUE(s.certified) << s.FullReport();
  EXPECT_EQ(s.termination, CertifyTerminationReason::kCertified);
  EXPECT_GE(s.lambda_min, -s.eta);
  EXPECT_NEAR(s.f_star, c.f_star, kReadmeRelativeTolerance * c.f_star + kReadmeRounding) << s.FullReport();
  EXPECT_LE(s.suboptimality_bound, 1e-8 * s.f_star);
  // The tests' own evaluation of the written solution.
  const std::string solution = testing::TempDir() + "/solution.g2o";
  WriteG2o(solution, graph, s.poses);
  const double reference =
      testing::ReferenceCost(testing::ReadReferenceGraph(path), testing::ReadReferenceGraph(solution).vertices);
  EXPECT_NEAR(s.f_star, reference, kOwnEvaluationTolerance * reference);
}

INSTANTIATE_TEST_SUITE_P(Graphs, CertifyDataset, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<DatasetCase>& info) {
                           std::string name = info.param.file;
                           name = name.substr(0, name.find('.'));
                           for (char& ch : name)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return name;
                         });

}  // namespace
}  // namespace asapp
