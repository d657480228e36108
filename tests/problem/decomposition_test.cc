// The decomposition behind the distributed algorithm (paper eq. (8)):
//   f(X) = sum_a h_a(X) + sum_{a<b} f_ab(X),
// h_a over robot a's private edges, f_ab over the edges shared by robots a and b (each once). With
// fresh separators, robot a's LocalProblem cost is h_a + sum_b f_ab and its gradients are robot a's
// columns of the global gradients.
#include <gtest/gtest.h>

#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "asapp/geometry/lifted.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/partition.h"
#include "asapp/problem/lifted_problem.h"
#include "asapp/problem/local_problem.h"
#include "problem/random_graph.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

using testing::SeedLabel;

constexpr double kTolerance = 1e-10;  // relative; sums of the same terms in a different order
constexpr int kSeeds = 3;

struct Case {
  int d;
  int r;
};

std::string CaseName(const ::testing::TestParamInfo<Case>& info) {
  return "d" + std::to_string(info.param.d) + "r" + std::to_string(info.param.r);
}

// The columns of pose blocks `poses` of X, side by side.
Matrix Columns(const Matrix& X, const std::vector<std::size_t>& poses, int d) {
  Matrix out(X.rows(), (d + 1) * static_cast<Index>(poses.size()));
  for (std::size_t k = 0; k < poses.size(); ++k)
    out.middleCols(static_cast<Index>(k) * (d + 1), d + 1) = X.middleCols(static_cast<Index>(poses[k]) * (d + 1), d + 1);
  return out;
}

// Indices of the scalar rows/columns of pose blocks `poses`.
std::vector<Index> ScalarIndices(const std::vector<std::size_t>& poses, int d) {
  std::vector<Index> out;
  for (std::size_t k : poses)
    for (int c = 0; c <= d; ++c) out.push_back(static_cast<Index>(k) * (d + 1) + c);
  return out;
}

// The submatrix of the dense Q with rows of pose blocks `rows` and columns of pose blocks `cols`.
Matrix SubBlocks(const Matrix& Q, const std::vector<std::size_t>& rows, const std::vector<std::size_t>& cols,
                 int d) {
  const std::vector<Index> ri = ScalarIndices(rows, d), ci = ScalarIndices(cols, d);
  Matrix out(static_cast<Index>(ri.size()), static_cast<Index>(ci.size()));
  for (std::size_t i = 0; i < ri.size(); ++i)
    for (std::size_t j = 0; j < ci.size(); ++j) out(static_cast<Index>(i), static_cast<Index>(j)) = Q(ri[i], ci[j]);
  return out;
}

// The shared edges of the graph grouped by robot pair (a, b), a < b, computed from the partition
// alone (not from RobotView), so that the views can be checked against it.
std::map<std::pair<int, int>, Measurements> SharedEdgesByPair(const PoseGraph& graph, const Partition& partition) {
  std::map<std::pair<int, int>, Measurements> out;
  for (const RelativeMeasurement& m : graph.measurements()) {
    const int a = partition.robot_of_pose[m.i], b = partition.robot_of_pose[m.j];
    if (a != b) out[{std::min(a, b), std::max(a, b)}].push_back(m);
  }
  return out;
}

// Checks the decomposition of the cost of `graph` at X into robots, and every robot's local problem.
void ExpectDecompositionHolds(const PoseGraph& graph, int num_robots, const Matrix& X) {
  SCOPED_TRACE(std::to_string(num_robots) + " robots");
  const int d = graph.dim();
  const std::size_t n = graph.num_poses();
  const LiftedProblem global(graph);
  const double f = global.Cost(X);
  const Matrix G = global.EuclideanGradient(X);
  const Matrix grad = global.RiemannianGradient(X);
  const Partition partition = PartitionContiguous(n, num_robots);
  const auto shared = SharedEdgesByPair(graph, partition);

  std::map<std::pair<int, int>, double> f_ab;
  double sum = 0.0;
  for (const auto& [pair, edges] : shared) {
    f_ab[pair] = LiftedProblem(d, n, edges).Cost(X);
    sum += f_ab[pair];
  }
  std::size_t edge_count = 0;
  for (const auto& [pair, edges] : shared) edge_count += edges.size();

  for (int a = 0; a < num_robots; ++a) {
    SCOPED_TRACE("robot " + std::to_string(a));
    const RobotView view = MakeRobotView(graph, partition, a);
    const double h_a = LiftedProblem(d, n, view.private_edges).Cost(X);
    sum += h_a;
    edge_count += view.private_edges.size();

    // The view's shared edges are exactly the edges of the pairs that contain a.
    double expected_local = h_a;
    std::size_t shared_of_a = 0;
    for (const auto& [pair, edges] : shared) {
      if (pair.first != a && pair.second != a) continue;
      expected_local += f_ab.at(pair);
      shared_of_a += edges.size();
    }
    EXPECT_EQ(view.shared_edges.size(), shared_of_a);

    const LocalProblem local(view);
    ASSERT_EQ(local.own_poses(), partition.poses_of_robot[static_cast<std::size_t>(a)]);
    const Matrix Xa = local.ExtractOwn(X), Xhat = local.ExtractNeighbours(X);
    EXPECT_EQ((Xa - Columns(X, local.own_poses(), d)).norm(), 0.0) << "ExtractOwn took the wrong columns";
    EXPECT_EQ((Xhat - Columns(X, local.neighbour_poses(), d)).norm(), 0.0)
        << "ExtractNeighbours took the wrong columns";

    // The local Laplacian is the global one restricted to the robot's rows (Q_aa holds the private
    // edges and the own-endpoint blocks of the shared ones; Q_as the couplings to the neighbours).
    const Matrix Qd = Matrix(global.Q());
    const double qscale = std::max(1.0, Qd.norm());
    EXPECT_LE((Matrix(local.Q_aa()) - SubBlocks(Qd, local.own_poses(), local.own_poses(), d)).norm(),
              kTolerance * qscale)
        << "Q_aa is not the global Q on the robot's poses";
    if (local.num_neighbour_poses() > 0) {
      EXPECT_LE((Matrix(local.Q_as()) - SubBlocks(Qd, local.own_poses(), local.neighbour_poses(), d)).norm(),
                kTolerance * qscale)
          << "Q_as is not the global Q between own and neighbour poses";
    }

    EXPECT_NEAR(local.Cost(Xa, Xhat), expected_local, kTolerance * std::max(1.0, f))
        << "local cost != h_a + sum_b f_ab";
    const Matrix own_G = Columns(G, local.own_poses(), d);
    const Matrix own_grad = Columns(grad, local.own_poses(), d);
    EXPECT_LE((local.EuclideanGradient(Xa, Xhat) - own_G).norm(), kTolerance * std::max(1.0, G.norm()))
        << "local Euclidean gradient != robot's columns of 2 X Q";
    EXPECT_LE((local.RiemannianGradient(Xa, Xhat) - own_grad).norm(), kTolerance * std::max(1.0, G.norm()))
        << "local Riemannian gradient != robot's columns of the global one";
  }
  EXPECT_EQ(edge_count, graph.num_measurements()) << "edges lost or counted twice";
  EXPECT_NEAR(sum, f, kTolerance * std::max(1.0, f)) << "sum_a h_a + sum_{a<b} f_ab != f";
}

class Decomposition : public ::testing::TestWithParam<Case> {};

TEST_P(Decomposition, SplitsTheCostAndGradientOfRandomGraphs) {
  const auto [d, r] = GetParam();
  for (int s = 0; s < kSeeds; ++s) {
    const unsigned seed = 10u + static_cast<unsigned>(s);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    const std::size_t n = 20;
    const PoseGraph graph = testing::MakeGraph(d, n, testing::RandomMeasurements(d, n, 25, rng));
    const Matrix X = RandomLiftedPoint(r, d, static_cast<Index>(n), rng);
    for (int robots : {1, 2, 3, 5}) ExpectDecompositionHolds(graph, robots, X);
  }
}

TEST_P(Decomposition, SplitsTheCostAndGradientOfDataGraphs) {
  const auto [d, r] = GetParam();
  const PoseGraph graph = ReadG2o(testing::DataPath(d == 2 ? "tiny_2d.g2o" : "tiny_3d.g2o"));
  std::mt19937 rng(20);
  SCOPED_TRACE(SeedLabel(20));
  const Matrix X = LiftPoses(graph.initial_estimate(), RandomLift(r, d, rng));
  for (int robots : {2, 3, 5}) ExpectDecompositionHolds(graph, robots, X);
}

INSTANTIATE_TEST_SUITE_P(AllShapes, Decomposition,
                         ::testing::Values(Case{2, 2}, Case{2, 5}, Case{3, 3}, Case{3, 5}), CaseName);

// sum_a g_a counts every shared edge twice: sum_a g_a = f + sum_{a<b} f_ab. And the local
// Laplacian blocks have the right shapes, Q_aa and Q_ss symmetric.
TEST(LocalProblem, LocalCostsCountSharedEdgesOncePerEndpoint) {
  std::mt19937 rng(30);
  SCOPED_TRACE(SeedLabel(30));
  for (int d : {2, 3}) {
    const std::size_t n = 15;
    const PoseGraph graph = testing::MakeGraph(d, n, testing::RandomMeasurements(d, n, 20, rng));
    const Partition partition = PartitionContiguous(n, 3);
    const Matrix X = RandomLiftedPoint(5, d, static_cast<Index>(n), rng);
    double shared_cost = 0.0;
    for (const auto& [pair, edges] : SharedEdgesByPair(graph, partition))
      shared_cost += LiftedProblem(d, n, edges).Cost(X);
    double local_sum = 0.0;
    for (int a = 0; a < 3; ++a) {
      const LocalProblem local(MakeRobotView(graph, partition, a));
      local_sum += local.Cost(local.ExtractOwn(X), local.ExtractNeighbours(X));
      const Matrix Qaa = local.Q_aa(), Qas = local.Q_as(), Qss = local.Q_ss();
      EXPECT_EQ(Qaa.rows(), (d + 1) * local.num_own_poses());
      EXPECT_EQ(Qas.cols(), (d + 1) * local.num_neighbour_poses());
      EXPECT_LE((Qaa - Qaa.transpose()).norm(), kTolerance * Qaa.norm());
      EXPECT_LE((Qss - Qss.transpose()).norm(), kTolerance * std::max(1.0, Qss.norm()));
    }
    const double f = LiftedProblem(graph).Cost(X);
    EXPECT_NEAR(local_sum, f + shared_cost, kTolerance * f);
  }
}

}  // namespace
}  // namespace asapp
