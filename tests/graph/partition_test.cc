// Tests of the partition of a pose graph among robots and of each robot's view of it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "asapp/common/errors.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/partition.h"
#include "asapp/graph/symbol_key.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

using EdgeList = std::vector<std::pair<std::size_t, std::size_t>>;

RelativeMeasurement Edge2D(std::size_t i, std::size_t j) {
  RelativeMeasurement m;
  m.i = i;
  m.j = j;
  m.R = Matrix::Identity(2, 2);
  m.t = Vector::Zero(2);
  return m;
}

PoseGraph GraphFromEdges(std::vector<std::uint64_t> ids, const EdgeList& edges) {
  Measurements ms;
  for (const auto& [i, j] : edges) ms.push_back(Edge2D(i, j));
  return PoseGraph(2, std::move(ids), std::move(ms));
}

std::vector<std::uint64_t> PlainIds(std::size_t n) {
  std::vector<std::uint64_t> ids(n);
  for (std::size_t k = 0; k < n; ++k) ids[k] = k;
  return ids;
}

EdgeList Endpoints(const Measurements& ms) {
  EdgeList out;
  for (const RelativeMeasurement& m : ms) out.emplace_back(m.i, m.j);
  return out;
}

std::string InvalidInputMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "<no error>";
}

// --- PartitionContiguous -------------------------------------------------------------------------

TEST(PartitionContiguous, BlocksDifferByAtMostOneAndCoverAllPosesInOrder) {
  for (std::size_t n : {1u, 2u, 7u, 10u, 12u, 101u}) {
    for (int robots = 1; robots <= static_cast<int>(std::min<std::size_t>(n, 9)); ++robots) {
      SCOPED_TRACE("n = " + std::to_string(n) + ", robots = " + std::to_string(robots));
      const Partition p = PartitionContiguous(n, robots);
      ASSERT_EQ(p.num_robots, robots);
      ASSERT_EQ(p.poses_of_robot.size(), static_cast<std::size_t>(robots));
      ASSERT_EQ(p.robot_of_pose.size(), n);
      std::size_t smallest = n, largest = 0, next = 0;
      for (int r = 0; r < robots; ++r) {
        const auto& block = p.poses_of_robot[static_cast<std::size_t>(r)];
        smallest = std::min(smallest, block.size());
        largest = std::max(largest, block.size());
        for (std::size_t k = 0; k < block.size(); ++k) {
          EXPECT_EQ(block[k], next) << "robot " << r << " position " << k;
          EXPECT_EQ(p.robot_of_pose[block[k]], r);
          EXPECT_EQ(p.local_index[block[k]], k);
          ++next;
        }
      }
      EXPECT_EQ(next, n);
      EXPECT_GE(smallest, 1u);
      EXPECT_LE(largest - smallest, 1u);
      EXPECT_THAT(p.robot_letters, ::testing::Each(0));
    }
  }
}

TEST(PartitionContiguous, SevenPosesForThreeRobots) {
  const Partition p = PartitionContiguous(7, 3);
  EXPECT_THAT(p.robot_of_pose, ElementsAre(0, 0, 1, 1, 2, 2, 2));
}

TEST(PartitionContiguous, MoreRobotsThanPosesIsRejected) {
  const std::string msg = InvalidInputMessage([] { PartitionContiguous(3, 4); });
  EXPECT_EQ(msg, "expected at most 3 robots for a graph of 3 poses, found '4'");
}

TEST(PartitionContiguous, FewerThanOneRobotIsRejected) {
  EXPECT_EQ(InvalidInputMessage([] { PartitionContiguous(3, 0); }), "expected at least 1 robot, found '0'");
  EXPECT_EQ(InvalidInputMessage([] { PartitionContiguous(3, -2); }), "expected at least 1 robot, found '-2'");
}

// --- Symbol keys -----------------------------------------------------------------------------------

// Poses c0, a0, a1, b0, b1 (as input), joined in a chain a0-a1-b0-b1-c0.
PoseGraph ThreeLetterGraph() {
  std::vector<std::uint64_t> ids = {MakeSymbolKey('a', 0), MakeSymbolKey('a', 1), MakeSymbolKey('b', 0),
                                    MakeSymbolKey('b', 1), MakeSymbolKey('c', 0)};
  return GraphFromEdges(std::move(ids), {{0, 1}, {1, 2}, {2, 3}, {3, 4}});
}

TEST(PartitionBySymbolKeys, RobotsAreOrderedByLetter) {
  const Partition p = PartitionBySymbolKeys(ThreeLetterGraph());
  EXPECT_EQ(p.num_robots, 3);
  EXPECT_THAT(p.robot_letters, ElementsAre('a', 'b', 'c'));
  EXPECT_THAT(p.robot_of_pose, ElementsAre(0, 0, 1, 1, 2));
  ASSERT_EQ(p.poses_of_robot.size(), 3u);
  EXPECT_THAT(p.poses_of_robot[0], ElementsAre(0u, 1u));
  EXPECT_THAT(p.poses_of_robot[1], ElementsAre(2u, 3u));
  EXPECT_THAT(p.poses_of_robot[2], ElementsAre(4u));
  EXPECT_THAT(p.local_index, ElementsAre(0u, 1u, 0u, 1u, 0u));
}

TEST(PartitionBySymbolKeys, LettersAreOrderedEvenWhenInputIsNot) {
  // Input order z, m, b: the graph sorts ids, so robots follow letter order.
  std::ostringstream text;
  text << "EDGE_SE2 " << MakeSymbolKey('z', 3) << ' ' << MakeSymbolKey('m', 1) << " 1 0 0 1 0 0 1 0 1\n"
       << "EDGE_SE2 " << MakeSymbolKey('m', 1) << ' ' << MakeSymbolKey('b', 9) << " 1 0 0 1 0 0 1 0 1\n";
  std::istringstream in(text.str());
  const PoseGraph graph = ReadG2o(in, "keys.g2o");
  const Partition p = PartitionBySymbolKeys(graph);
  EXPECT_THAT(p.robot_letters, ElementsAre('b', 'm', 'z'));
  EXPECT_EQ(graph.id(p.poses_of_robot[0][0]), MakeSymbolKey('b', 9));
  EXPECT_EQ(graph.id(p.poses_of_robot[2][0]), MakeSymbolKey('z', 3));
}

TEST(PartitionBySymbolKeys, PlainIdsAreRejected) {
  const PoseGraph graph = GraphFromEdges(PlainIds(3), {{0, 1}, {1, 2}});
  EXPECT_THAT(InvalidInputMessage([&] { PartitionBySymbolKeys(graph); }), HasSubstr("expected symbol keys"));
}

TEST(PartitionGraph, SymbolKeysWithMatchingOrZeroRobotCount) {
  const PoseGraph graph = ThreeLetterGraph();
  EXPECT_EQ(PartitionGraph(graph, 0).num_robots, 3);
  EXPECT_EQ(PartitionGraph(graph, 3).num_robots, 3);
}

TEST(PartitionGraph, SymbolKeyRobotCountMismatchIsRejected) {
  const PoseGraph graph = ThreeLetterGraph();
  EXPECT_EQ(InvalidInputMessage([&] { PartitionGraph(graph, 2); }),
            "expected --robots 3 (the graph's symbol keys name that many robots), found '2'");
}

TEST(PartitionGraph, PlainIdsAreSplitContiguously) {
  const PoseGraph graph = GraphFromEdges(PlainIds(5), {{0, 1}, {1, 2}, {2, 3}, {3, 4}});
  const Partition p = PartitionGraph(graph, 2);
  EXPECT_THAT(p.robot_of_pose, ElementsAre(0, 0, 1, 1, 1));
  EXPECT_THAT(InvalidInputMessage([&] { PartitionGraph(graph, 6); }), HasSubstr("expected at most 5 robots"));
}

// --- MakeRobotView ---------------------------------------------------------------------------------

// Eight poses split 0-1 | 2-3-4 | 5-6-7 among three robots.
//   e0 0-1 private r0   e1 1-2 shared r0/r1   e2 2-3 private r1   e3 3-4 private r1
//   e4 4-5 shared r1/r2 e5 5-6 private r2     e6 6-7 private r2   e7 7-1 shared r2/r0
//   e8 0-2 shared r0/r1 (a second edge between the same two robots)
const EdgeList kHandEdges = {{0, 1}, {1, 2}, {2, 3}, {3, 4}, {4, 5}, {5, 6}, {6, 7}, {7, 1}, {0, 2}};

TEST(MakeRobotView, HandBuiltGraphRobotZero) {
  const PoseGraph graph = GraphFromEdges(PlainIds(8), kHandEdges);
  const Partition p = PartitionContiguous(8, 3);
  const RobotView v = MakeRobotView(graph, p, 0);
  EXPECT_EQ(v.robot, 0);
  EXPECT_EQ(v.dim, 2);
  EXPECT_THAT(v.own_poses, ElementsAre(0u, 1u));
  EXPECT_EQ(Endpoints(v.private_edges), (EdgeList{{0, 1}}));
  EXPECT_EQ(Endpoints(v.shared_edges), (EdgeList{{1, 2}, {7, 1}, {0, 2}}));
  EXPECT_THAT(v.separators, ElementsAre(0u, 1u));
  EXPECT_THAT(v.neighbour_poses, ElementsAre(2u, 7u));
  EXPECT_THAT(v.neighbour_pose_owner, ElementsAre(1, 2));
  EXPECT_THAT(v.neighbours, ElementsAre(1, 2));
}

TEST(MakeRobotView, HandBuiltGraphRobotOne) {
  const PoseGraph graph = GraphFromEdges(PlainIds(8), kHandEdges);
  const RobotView v = MakeRobotView(graph, PartitionContiguous(8, 3), 1);
  EXPECT_THAT(v.own_poses, ElementsAre(2u, 3u, 4u));
  EXPECT_EQ(Endpoints(v.private_edges), (EdgeList{{2, 3}, {3, 4}}));
  EXPECT_EQ(Endpoints(v.shared_edges), (EdgeList{{1, 2}, {4, 5}, {0, 2}}));
  EXPECT_THAT(v.separators, ElementsAre(2u, 4u));  // pose 3 stays private
  EXPECT_THAT(v.neighbour_poses, ElementsAre(0u, 1u, 5u));
  EXPECT_THAT(v.neighbour_pose_owner, ElementsAre(0, 0, 2));
  EXPECT_THAT(v.neighbours, ElementsAre(0, 2));
}

TEST(MakeRobotView, HandBuiltGraphRobotTwo) {
  const PoseGraph graph = GraphFromEdges(PlainIds(8), kHandEdges);
  const RobotView v = MakeRobotView(graph, PartitionContiguous(8, 3), 2);
  EXPECT_THAT(v.own_poses, ElementsAre(5u, 6u, 7u));
  EXPECT_EQ(Endpoints(v.private_edges), (EdgeList{{5, 6}, {6, 7}}));
  EXPECT_EQ(Endpoints(v.shared_edges), (EdgeList{{4, 5}, {7, 1}}));
  EXPECT_THAT(v.separators, ElementsAre(5u, 7u));  // pose 6 stays private
  EXPECT_THAT(v.neighbour_poses, ElementsAre(1u, 4u));
  EXPECT_THAT(v.neighbour_pose_owner, ElementsAre(0, 1));
  EXPECT_THAT(v.neighbours, ElementsAre(0, 1));
}

TEST(MakeRobotView, SingleRobotHasOnlyPrivateEdges) {
  const PoseGraph graph = GraphFromEdges(PlainIds(8), kHandEdges);
  const RobotView v = MakeRobotView(graph, PartitionContiguous(8, 1), 0);
  EXPECT_EQ(v.private_edges.size(), kHandEdges.size());
  EXPECT_TRUE(v.shared_edges.empty());
  EXPECT_TRUE(v.separators.empty());
  EXPECT_TRUE(v.neighbour_poses.empty());
  EXPECT_TRUE(v.neighbours.empty());
}

// Counts, over all robots' views, how often each edge (by endpoints and line) appears as private
// and as shared; every edge must be private to exactly one robot or shared by exactly two.
void ExpectEveryEdgeOwnedOnce(const PoseGraph& graph, const Partition& p) {
  std::vector<int> as_private(graph.num_measurements(), 0), as_shared(graph.num_measurements(), 0);
  auto index_of = [&graph](const RelativeMeasurement& m) {
    for (std::size_t e = 0; e < graph.num_measurements(); ++e) {
      const RelativeMeasurement& g = graph.measurements()[e];
      if (g.i == m.i && g.j == m.j && g.line == m.line) return e;
    }
    ADD_FAILURE() << "edge " << m.i << "-" << m.j << " is not in the graph";
    return std::size_t{0};
  };
  for (int r = 0; r < p.num_robots; ++r) {
    const RobotView v = MakeRobotView(graph, p, r);
    for (const RelativeMeasurement& m : v.private_edges) {
      EXPECT_EQ(p.robot_of_pose[m.i], r);
      EXPECT_EQ(p.robot_of_pose[m.j], r);
      ++as_private[index_of(m)];
    }
    for (const RelativeMeasurement& m : v.shared_edges) {
      EXPECT_NE(p.robot_of_pose[m.i], p.robot_of_pose[m.j]);
      EXPECT_TRUE(p.robot_of_pose[m.i] == r || p.robot_of_pose[m.j] == r);
      ++as_shared[index_of(m)];
    }
  }
  for (std::size_t e = 0; e < graph.num_measurements(); ++e) {
    SCOPED_TRACE("edge " + std::to_string(e));
    const bool ok = (as_private[e] == 1 && as_shared[e] == 0) || (as_private[e] == 0 && as_shared[e] == 2);
    EXPECT_TRUE(ok) << "private in " << as_private[e] << " views, shared in " << as_shared[e];
  }
}

TEST(MakeRobotView, EveryEdgeIsPrivateToOneRobotOrSharedByTwo) {
  {
    SCOPED_TRACE("hand-built graph, 3 robots");
    // Give each edge a distinct line so duplicates of endpoints can be told apart.
    Measurements ms;
    for (std::size_t e = 0; e < kHandEdges.size(); ++e) {
      ms.push_back(Edge2D(kHandEdges[e].first, kHandEdges[e].second));
      ms.back().line = e + 1;
    }
    const PoseGraph graph(2, PlainIds(8), ms);
    ExpectEveryEdgeOwnedOnce(graph, PartitionContiguous(8, 3));
  }
  for (const char* name : {"tiny_2d.g2o", "tiny_3d.g2o"}) {
    const PoseGraph graph = ReadG2o(asapp::testing::DataPath(name));
    for (int robots = 1; robots <= 5; ++robots) {
      SCOPED_TRACE(std::string(name) + ", " + std::to_string(robots) + " robots");
      ExpectEveryEdgeOwnedOnce(graph, PartitionContiguous(graph.num_poses(), robots));
    }
  }
}

TEST(MakeRobotView, SymbolKeyPartitionViews) {
  const PoseGraph graph = ThreeLetterGraph();
  const Partition p = PartitionBySymbolKeys(graph);
  const RobotView b = MakeRobotView(graph, p, 1);
  EXPECT_THAT(b.own_poses, ElementsAre(2u, 3u));
  EXPECT_EQ(Endpoints(b.private_edges), (EdgeList{{2, 3}}));
  EXPECT_EQ(Endpoints(b.shared_edges), (EdgeList{{1, 2}, {3, 4}}));
  EXPECT_THAT(b.neighbours, ElementsAre(0, 2));
}

TEST(MakeRobotViewDeathTest, RobotOutOfRangeAborts) {
  const PoseGraph graph = GraphFromEdges(PlainIds(8), kHandEdges);
  const Partition p = PartitionContiguous(8, 3);
  EXPECT_DEATH(MakeRobotView(graph, p, 3), "out of range");
}

}  // namespace
}  // namespace asapp
