// Tests of the g2o writer (write-then-read round trips) and of ReadG2oEstimate.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "asapp/common/errors.h"
#include "asapp/geometry/rotation.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/symbol_key.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

constexpr double kTolerance = 1e-12;  // poses and weights after a 17-digit round trip
constexpr unsigned kSeed = 20240917;

Matrix RandomRotation(int d, std::mt19937& rng) {
  std::normal_distribution<double> normal;
  if (d == 2) return Rotation2D(std::uniform_real_distribution<double>(-M_PI, M_PI)(rng));
  Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
  return q.normalized().toRotationMatrix();
}

Pose RandomPose(int d, std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 3.0);
  Pose p{RandomRotation(d, rng), Vector(d)};
  for (int k = 0; k < d; ++k) p.t(k) = normal(rng);
  return p;
}

// A connected graph over `ids` (ascending): a chain plus a few random extra edges, with random
// measurements and weights spanning several orders of magnitude.
PoseGraph RandomGraph(int d, const std::vector<std::uint64_t>& ids, std::mt19937& rng) {
  std::uniform_real_distribution<double> log_weight(-3.0, 4.0);
  std::uniform_int_distribution<std::size_t> pick(0, ids.size() - 1);
  Measurements edges;
  auto add = [&](std::size_t i, std::size_t j) {
    RelativeMeasurement m;
    m.i = i;
    m.j = j;
    const Pose p = RandomPose(d, rng);
    m.R = p.R;
    m.t = p.t;
    m.kappa = std::pow(10.0, log_weight(rng));
    m.tau = std::pow(10.0, log_weight(rng));
    edges.push_back(m);
  };
  for (std::size_t k = 0; k + 1 < ids.size(); ++k) add(k, k + 1);
  for (int extra = 0; extra < 4; ++extra) {
    const std::size_t i = pick(rng), j = pick(rng);
    if (i != j) add(i, j);
  }
  return PoseGraph(d, ids, std::move(edges));
}

Poses RandomPoses(int d, std::size_t n, std::mt19937& rng) {
  Poses poses;
  for (std::size_t k = 0; k < n; ++k) poses.push_back(RandomPose(d, rng));
  return poses;
}

PoseGraph ReadBack(const std::string& text) {
  std::istringstream in(text);
  return ReadG2o(in, "written.g2o");
}

void ExpectSamePoses(const Poses& actual, const Poses& expected) {
  ASSERT_EQ(actual.size(), expected.size());
  for (std::size_t k = 0; k < actual.size(); ++k) {
    SCOPED_TRACE("pose " + std::to_string(k));
    EXPECT_LE((actual[k].R - expected[k].R).norm(), kTolerance);
    EXPECT_LE((actual[k].t - expected[k].t).norm(), kTolerance * std::max(1.0, expected[k].t.norm()));
  }
}

void ExpectSameGraph(const PoseGraph& actual, const PoseGraph& expected) {
  EXPECT_EQ(actual.dim(), expected.dim());
  EXPECT_EQ(actual.ids(), expected.ids());
  ASSERT_EQ(actual.num_measurements(), expected.num_measurements());
  for (std::size_t e = 0; e < actual.num_measurements(); ++e) {
    SCOPED_TRACE("edge " + std::to_string(e));
    const RelativeMeasurement& a = actual.measurements()[e];
    const RelativeMeasurement& b = expected.measurements()[e];
    EXPECT_EQ(a.i, b.i);
    EXPECT_EQ(a.j, b.j);
    EXPECT_LE((a.R - b.R).norm(), kTolerance);
    EXPECT_LE((a.t - b.t).norm(), kTolerance * std::max(1.0, b.t.norm()));
    EXPECT_LE(std::abs(a.kappa - b.kappa), kTolerance * b.kappa) << a.kappa << " vs " << b.kappa;
    EXPECT_LE(std::abs(a.tau - b.tau), kTolerance * b.tau) << a.tau << " vs " << b.tau;
  }
}

std::vector<std::uint64_t> SparseIds(std::size_t n) {
  std::vector<std::uint64_t> ids;
  for (std::size_t k = 0; k < n; ++k) ids.push_back(3 + 7 * k);
  return ids;
}

class G2oRoundTrip : public ::testing::TestWithParam<int> {};

TEST_P(G2oRoundTrip, GraphWithoutPosesKeepsIdsMeasurementsAndWeights) {
  const int d = GetParam();
  const unsigned seed = kSeed;
  SCOPED_TRACE("seed " + std::to_string(seed) + ", d = " + std::to_string(d));
  std::mt19937 rng(seed);
  const PoseGraph graph = RandomGraph(d, SparseIds(9), rng);
  std::ostringstream out;
  WriteG2o(out, graph);
  EXPECT_THAT(out.str(), ::testing::Not(HasSubstr("VERTEX")));
  const PoseGraph back = ReadBack(out.str());
  ExpectSameGraph(back, graph);
  EXPECT_FALSE(back.has_initial_estimate());
}

TEST_P(G2oRoundTrip, GraphWithPosesKeepsThePoses) {
  const int d = GetParam();
  const unsigned seed = kSeed + 1;
  SCOPED_TRACE("seed " + std::to_string(seed) + ", d = " + std::to_string(d));
  std::mt19937 rng(seed);
  const PoseGraph graph = RandomGraph(d, SparseIds(8), rng);
  const Poses poses = RandomPoses(d, graph.num_poses(), rng);
  std::ostringstream out;
  WriteG2o(out, graph, poses);
  const PoseGraph back = ReadBack(out.str());
  ExpectSameGraph(back, graph);
  ASSERT_TRUE(back.has_initial_estimate());
  ExpectSamePoses(back.initial_estimate(), poses);
}

TEST_P(G2oRoundTrip, InitialEstimateIsWrittenWhenNoPosesAreGiven) {
  const int d = GetParam();
  const unsigned seed = kSeed + 2;
  SCOPED_TRACE("seed " + std::to_string(seed) + ", d = " + std::to_string(d));
  std::mt19937 rng(seed);
  PoseGraph graph = RandomGraph(d, SparseIds(5), rng);
  const Poses initial = RandomPoses(d, graph.num_poses(), rng);
  graph.set_initial_estimate(initial);
  std::ostringstream out;
  WriteG2o(out, graph);
  const PoseGraph back = ReadBack(out.str());
  ExpectSamePoses(back.initial_estimate(), initial);
}

TEST_P(G2oRoundTrip, SymbolKeysSurvive) {
  const int d = GetParam();
  const unsigned seed = kSeed + 3;
  SCOPED_TRACE("seed " + std::to_string(seed) + ", d = " + std::to_string(d));
  std::mt19937 rng(seed);
  const std::vector<std::uint64_t> ids = {MakeSymbolKey('a', 0), MakeSymbolKey('a', 1), MakeSymbolKey('a', 2),
                                          MakeSymbolKey('b', 0), MakeSymbolKey('b', 5), MakeSymbolKey('c', 1)};
  const PoseGraph graph = RandomGraph(d, ids, rng);
  const Poses poses = RandomPoses(d, graph.num_poses(), rng);
  std::ostringstream out;
  WriteG2o(out, graph, poses);
  const PoseGraph back = ReadBack(out.str());
  EXPECT_TRUE(back.HasSymbolKeys());
  ExpectSameGraph(back, graph);
  ExpectSamePoses(back.initial_estimate(), poses);
}

TEST_P(G2oRoundTrip, EstimateReadsBackWrittenPoses) {
  const int d = GetParam();
  const unsigned seed = kSeed + 4;
  SCOPED_TRACE("seed " + std::to_string(seed) + ", d = " + std::to_string(d));
  std::mt19937 rng(seed);
  const PoseGraph graph = RandomGraph(d, SparseIds(7), rng);
  const Poses poses = RandomPoses(d, graph.num_poses(), rng);
  std::ostringstream out;
  WriteG2oPoses(out, graph, poses);
  EXPECT_THAT(out.str(), ::testing::Not(HasSubstr("EDGE")));
  std::istringstream in(out.str());
  ExpectSamePoses(ReadG2oEstimate(in, "estimate.g2o", graph), poses);
}

INSTANTIATE_TEST_SUITE_P(Dimensions, G2oRoundTrip, ::testing::Values(2, 3),
                         [](const ::testing::TestParamInfo<int>& info) { return std::to_string(info.param) + "D"; });

TEST(WriteG2o, FileVersionRoundTripsTheRepositoryGraph) {
  const PoseGraph graph = ReadG2o(asapp::testing::DataPath("tiny_3d.g2o"));
  const std::string path = asapp::testing::TempDir() + "/copy.g2o";
  WriteG2o(path, graph);
  const PoseGraph back = ReadG2o(path);
  ExpectSameGraph(back, graph);
  ExpectSamePoses(back.initial_estimate(), graph.initial_estimate());
  ExpectSamePoses(ReadG2oEstimate(path, graph), graph.initial_estimate());
}

TEST(WriteG2o, UnwritablePathThrowsInvalidInput) {
  const PoseGraph graph = ReadG2o(asapp::testing::DataPath("tiny_2d.g2o"));
  EXPECT_THROW(WriteG2o(asapp::testing::TempDir() + "/no/such/dir/out.g2o", graph), InvalidInput);
}

// --- ReadG2oEstimate errors ----------------------------------------------------------------------

// A 2D graph over ids 0, 1, 2.
PoseGraph SmallGraph2D() {
  std::istringstream in(
      "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n"
      "EDGE_SE2 1 2 1 0 0 1 0 0 1 0 1\n");
  return ReadG2o(in, "graph.g2o");
}

std::string EstimateError(const std::string& text, const PoseGraph& graph) {
  std::istringstream in(text);
  try {
    ReadG2oEstimate(in, "est.g2o", graph);
  } catch (const ParseError& e) {
    return e.what();
  }
  return "<no error>";
}

TEST(ReadG2oEstimate, MissingVertexIsRejected) {
  EXPECT_EQ(EstimateError("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 2 0 0 0\n", SmallGraph2D()),
            "est.g2o:3: expected a VERTEX line for every pose of the graph, found 'no vertex 1'");
}

TEST(ReadG2oEstimate, ExtraVertexIsRejectedAtItsLine) {
  EXPECT_EQ(EstimateError("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 0 0 0\nVERTEX_SE2 9 0 0 0\nVERTEX_SE2 2 0 0 0\n",
                          SmallGraph2D()),
            "est.g2o:3: expected a vertex of the graph, found '9'");
}

TEST(ReadG2oEstimate, DimensionMismatchIsRejected) {
  EXPECT_EQ(EstimateError("# 3D\nVERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n", SmallGraph2D()),
            "est.g2o:2: expected a 2D estimate (the graph is 2D), found '3D'");
}

TEST(ReadG2oEstimate, FileWithoutVerticesIsRejected) {
  EXPECT_THAT(EstimateError("EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n", SmallGraph2D()),
              StartsWith("est.g2o:2: expected VERTEX lines with an estimate of every pose"));
}

TEST(ReadG2oEstimate, MalformedVertexIsRejected) {
  EXPECT_EQ(EstimateError("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 0 zero 0\nVERTEX_SE2 2 0 0 0\n", SmallGraph2D()),
            "est.g2o:2: expected a number for y, found 'zero'");
}

TEST(ReadG2oEstimate, EdgesAndUnknownTagsAreIgnored) {
  const Poses poses = [] {
    std::istringstream in("VERTEX_SE2 2 5 6 0\nFOO 1\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\nVERTEX_SE2 0 1 2 0\n"
                          "VERTEX_SE2 1 3 4 0\n");
    return ReadG2oEstimate(in, "est.g2o", SmallGraph2D());
  }();
  ASSERT_EQ(poses.size(), 3u);
  EXPECT_NEAR(poses[0].t(0), 1.0, kTolerance);
  EXPECT_NEAR(poses[1].t(0), 3.0, kTolerance);
  EXPECT_NEAR(poses[2].t(0), 5.0, kTolerance);
}

TEST(ReadG2oEstimate, MissingFileNamesThePath) {
  const std::string path = asapp::testing::TempDir() + "/missing_estimate.g2o";
  try {
    ReadG2oEstimate(path, SmallGraph2D());
    ADD_FAILURE() << "no error for a missing file";
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(), StartsWith(path + ": expected a readable g2o file"));
  }
}

}  // namespace
}  // namespace asapp
