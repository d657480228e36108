// Per-robot graphs: a robot's file cut from the full graph, written and read back, gives the same
// view as the full graph does (same measurements, separators, neighbours, neighbour-pose owners,
// by vertex id); malformed per-robot files are refused with the reason.
#include <gtest/gtest.h>

#include <sstream>

#include "asapp/common/errors.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/robot_graph.h"
#include "asapp/graph/symbol_key.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

std::vector<std::uint64_t> Ids(const PoseGraph& g, const std::vector<std::size_t>& indices) {
  std::vector<std::uint64_t> out;
  for (std::size_t k : indices) out.push_back(g.id(k));
  return out;
}

TEST(RobotGraph, RoundTripGivesTheFullGraphsView) {
  const PoseGraph full = ReadG2o(testing::DataPath("sim3_small/graph.g2o"));
  const Partition partition = PartitionGraph(full, 0);
  ASSERT_EQ(partition.num_robots, 3);
  for (int a = 0; a < partition.num_robots; ++a) {
    std::stringstream file;
    WriteG2o(file, ExtractRobotGraph(full, partition, a));
    const PoseGraph part = ReadG2o(file, "robot_" + std::to_string(a) + ".g2o");
    const RobotView expected = MakeRobotView(full, partition, a);
    const RobotView view = MakeViewFromRobotGraph(part, a, partition.num_robots);
    EXPECT_EQ(Ids(part, view.own_poses), Ids(full, expected.own_poses));
    EXPECT_EQ(Ids(part, view.separators), Ids(full, expected.separators));
    EXPECT_EQ(Ids(part, view.neighbour_poses), Ids(full, expected.neighbour_poses));
    EXPECT_EQ(view.neighbours, expected.neighbours);
    EXPECT_EQ(view.neighbour_pose_owner, expected.neighbour_pose_owner);
    ASSERT_EQ(view.private_edges.size(), expected.private_edges.size());
    ASSERT_EQ(view.shared_edges.size(), expected.shared_edges.size());
    for (std::size_t k = 0; k < view.shared_edges.size(); ++k) {
      EXPECT_EQ(part.id(view.shared_edges[k].i), full.id(expected.shared_edges[k].i));
      EXPECT_EQ(part.id(view.shared_edges[k].j), full.id(expected.shared_edges[k].j));
      EXPECT_NEAR(view.shared_edges[k].kappa, expected.shared_edges[k].kappa, 1e-9 * expected.shared_edges[k].kappa);
      EXPECT_NEAR(view.shared_edges[k].tau, expected.shared_edges[k].tau, 1e-9 * expected.shared_edges[k].tau);
    }
    // Nothing else: the file holds only the robot's poses and the other ends of its closures.
    EXPECT_EQ(part.num_poses(), expected.own_poses.size() + expected.neighbour_poses.size());
  }
}

PoseGraph TwoPoseGraph(std::uint64_t a, std::uint64_t b) {
  RelativeMeasurement m;
  m.i = 0;
  m.j = 1;
  m.R = Matrix::Identity(2, 2);
  m.t = Vector::Ones(2);
  return PoseGraph(2, {a, b}, {m});
}

TEST(RobotGraph, RefusesPlainIdsLettersOutsideTheTeamAndForeignEdges) {
  EXPECT_THROW(MakeViewFromRobotGraph(TwoPoseGraph(0, 1), 0, 2), InvalidInput);
  EXPECT_THROW(MakeViewFromRobotGraph(TwoPoseGraph(MakeSymbolKey('a', 0), MakeSymbolKey('d', 0)), 0, 2), InvalidInput);
  // An edge between robots b and c in robot a's file.
  try {
    MakeViewFromRobotGraph(TwoPoseGraph(MakeSymbolKey('b', 0), MakeSymbolKey('c', 0)), 0, 3);
    FAIL() << "expected InvalidInput";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("robot 0"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(MakeViewFromRobotGraph(TwoPoseGraph(MakeSymbolKey('a', 0), MakeSymbolKey('b', 0)), 0, 2));
}

}  // namespace
}  // namespace asapp
