// The MLE cost on every benchmark graph of ASAPP_DATASETS (label `dataset`): asapp's reader and
// Laplacian-based cost against the independent reader and per-edge loop of
// tests/testing/reference_cost.h, at a seeded perturbed estimate; plus the vertex and edge counts
// of the benchmark folder's README (ASAPP_DATASETS).
#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>
#include <map>
#include <queue>
#include <random>
#include <string>
#include <vector>

#include "asapp/geometry/lifted.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/problem/evaluation.h"
#include "asapp/problem/lifted_problem.h"
#include "geometry/geometry_test_util.h"
#include "testing/reference_cost.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

using testing::SeedLabel;

constexpr double kDatasetTolerance = 1e-9;  // relative, asapp vs the reference loop
constexpr double kRotationNoise = 0.05;     // radians, per axis, for the perturbed estimates
constexpr double kTranslationNoise = 0.1;   // metres

struct DatasetCounts {
  int d;
  std::size_t poses;
  std::size_t edges;
};

// The table of the benchmark folder's README (ASAPP_DATASETS).
const std::map<std::string, DatasetCounts>& ExpectedCounts() {
  static const std::map<std::string, DatasetCounts> counts = {
      {"CSAIL.g2o", {2, 1045, 1172}},          {"input_INTEL_g2o.g2o", {2, 1228, 1483}},
      {"intel.g2o", {2, 1728, 2512}},          {"manhattan.g2o", {2, 3500, 5453}},
      {"kitti_00.g2o", {2, 4541, 4677}},       {"city10000.g2o", {2, 10000, 20687}},
      {"tinyGrid3D.g2o", {3, 9, 11}},          {"smallGrid3D.g2o", {3, 125, 297}},
      {"parking-garage.g2o", {3, 1661, 6275}}, {"sphere2500.g2o", {3, 2500, 4949}}};
  return counts;
}

// Poses from composing measurements along a breadth-first spanning tree from pose 0.
Poses ComposeSpanningTree(const PoseGraph& graph) {
  const std::size_t n = graph.num_poses();
  std::vector<std::vector<std::size_t>> incident(n);
  const Measurements& ms = graph.measurements();
  for (std::size_t e = 0; e < ms.size(); ++e) {
    incident[ms[e].i].push_back(e);
    incident[ms[e].j].push_back(e);
  }
  Poses poses(n);
  std::vector<bool> seen(n, false);
  poses[0] = Pose::Identity(graph.dim());
  seen[0] = true;
  std::queue<std::size_t> frontier;
  frontier.push(0);
  while (!frontier.empty()) {
    const std::size_t k = frontier.front();
    frontier.pop();
    for (std::size_t e : incident[k]) {
      const RelativeMeasurement& m = ms[e];
      const Pose rel{m.R, m.t};
      const std::size_t other = m.i == k ? m.j : m.i;
      if (seen[other]) continue;
      poses[other] = m.i == k ? poses[k] * rel : poses[k] * rel.Inverse();
      seen[other] = true;
      frontier.push(other);
    }
  }
  return poses;
}

// Each pose rotated by a small random rotation and moved by Gaussian noise.
Poses Perturb(const Poses& poses, std::mt19937& rng) {
  Poses out;
  for (const Pose& p : poses) {
    const int d = p.dim();
    out.push_back(Pose{p.R * testing::SmallRandomRotation(d, kRotationNoise, rng),
                       p.t + kTranslationNoise * testing::GaussianMatrix(d, 1, rng).col(0)});
  }
  return out;
}

TEST(MleCostDataset, MatchesTheReferenceCostOnEveryBenchmarkGraph) {
  ASAPP_DATASET_DIR_OR_SKIP(dir);
  std::vector<std::string> missing;
  for (const std::string& name : testing::DatasetNames()) {
    SCOPED_TRACE(name);
    const std::string path = dir + "/" + name;
    if (!std::filesystem::exists(path)) {
      if (testing::DatasetsRequired()) ADD_FAILURE() << "missing dataset " << path;
      missing.push_back(name);
      continue;
    }
    const PoseGraph graph = ReadG2o(path);
    const testing::RefGraph ref = testing::ReadReferenceGraph(path);
    const auto expected = ExpectedCounts().find(name);
    ASSERT_NE(expected, ExpectedCounts().end()) << "no expected counts for " << name;
    EXPECT_EQ(graph.dim(), expected->second.d);
    EXPECT_EQ(graph.num_poses(), expected->second.poses);
    EXPECT_EQ(graph.num_measurements(), expected->second.edges);
    EXPECT_EQ(ref.edges.size(), expected->second.edges) << "reference reader";
    if (!ref.vertices.empty()) {
      EXPECT_EQ(ref.vertices.size(), expected->second.poses) << "reference reader";
    }

    const unsigned seed = static_cast<unsigned>(graph.num_measurements());
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    const Poses base = graph.has_initial_estimate() ? graph.initial_estimate() : ComposeSpanningTree(graph);
    const Poses estimate = Perturb(base, rng);
    std::map<std::uint64_t, testing::RefPose> by_id;
    for (std::size_t k = 0; k < estimate.size(); ++k) by_id[graph.id(k)] = {estimate[k].R, estimate[k].t};
    const double reference = testing::ReferenceCost(ref, by_id);
    ASSERT_GT(reference, 0.0);
    EXPECT_NEAR(MleCost(graph, estimate), reference, kDatasetTolerance * reference);
    const Matrix X = LiftPoses(estimate, RandomLift(5, graph.dim(), rng));
    EXPECT_NEAR(LiftedProblem(graph).Cost(X), reference, kDatasetTolerance * reference) << "lifted, r = 5";
  }
  if (!missing.empty()) {
    std::string list;
    for (const std::string& name : missing) list += " " + name;
    if (missing.size() == testing::DatasetNames().size()) GTEST_SKIP() << "no benchmark graph in " << dir;
    std::cout << "[   NOTE   ] not in " << dir << ":" << list << "\n";
  }
}

}  // namespace
}  // namespace asapp
