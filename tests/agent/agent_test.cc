// Agents driven by hand (hand_team.h: the test plays the network and the clock): the spanning-tree
// alignment, its robustness to one bad loop closure and the phases of --init chordal.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>

#include "asapp/agent/agent.h"
#include "asapp/agent/local_initialization.h"
#include "asapp/geometry/lifted.h"
#include "asapp/geometry/rotation.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/partition.h"
#include "asapp/graph/simulation.h"
#include "testing/test_util.h"
#include "hand_team.h"

// In asapp::testing, with the hand team (hand_team.h).
namespace asapp::testing {
namespace {


constexpr double kExactAlignment = 1e-9;     // noise-free measurements: the frame is exact
constexpr double kMisalignment = 1e-2;       // a wrong frame is off by far more than this
constexpr double kPi = 3.14159265358979323846;

/// Indices of the measurements joining robot a and robot b.
std::vector<std::size_t> EdgesBetween(const PoseGraph& graph, const Partition& p, int a, int b) {
  std::vector<std::size_t> edges;
  for (std::size_t e = 0; e < graph.num_measurements(); ++e) {
    const int ri = p.robot_of_pose[graph.measurements()[e].i], rj = p.robot_of_pose[graph.measurements()[e].j];
    if ((ri == a && rj == b) || (ri == b && rj == a)) edges.push_back(e);
  }
  return edges;
}

TEST(AgentAlignment, SpanningTreePutsEveryRobotIntoRobotZerosFrame) {
  const ExactScenario s = MakeExactScenario(3);
  const Partition partition = PartitionGraph(s.graph, 0);
  for (bool local_chordal : {true, false}) {
    SCOPED_TRACE(std::string("scenario seed 3, lift seed 11, own trajectory by ") +
                 (local_chordal ? "local chordal" : "odometry tree"));
    AgentOptions options;
    options.local_chordal = local_chordal;
    HandTeam team(s.graph, partition, options, 11);
    team.InitializeAll();
    EXPECT_TRUE(team.agent(0).aligned());
    EXPECT_FALSE(team.agent(1).aligned());
    EXPECT_FALSE(team.agent(2).aligned());
    // Robot 2 meets only robot 1: it can align only after robot 1 did (two hops from robot 0).
    ASSERT_EQ(team.views[2].neighbours, std::vector<int>{1});
    const int rounds = team.AlignByRounds();
    for (int a = 0; a < 3; ++a) ASSERT_TRUE(team.agent(a).ready()) << "robot " << a;
    EXPECT_GE(rounds, 2);
    const auto [rot, trans] = team.FrameError(s.truth);
    EXPECT_LE(rot, kExactAlignment);
    EXPECT_LE(trans, kExactAlignment);
  }
}

// The phases of --init chordal: robot 0 starts in kChordal (its frame is the team's), the others
// in kAligning; a robot moves to kChordal when it joins the frame and to kOptimising when its
// chordal stages end, never back; every robot ends in kOptimising, ready.
TEST(AgentPhase, ChordalInitWalksAligningChordalOptimising) {
  const ExactScenario s = MakeExactScenario(3);
  const Partition partition = PartitionGraph(s.graph, 0);
  AgentOptions options;
  options.init = InitMethod::kChordal;
  HandTeam team(s.graph, partition, options, 11);
  team.InitializeAll();
  EXPECT_EQ(team.agent(0).phase(), AgentPhase::kChordal);
  EXPECT_EQ(team.agent(1).phase(), AgentPhase::kAligning);
  EXPECT_EQ(team.agent(2).phase(), AgentPhase::kAligning);
  std::vector<AgentPhase> last(3, AgentPhase::kAligning);
  std::vector<bool> saw_chordal(3, false);
  for (int round = 0; round < 5000; ++round) {
    bool all_ready = true;
    for (int a = 0; a < 3; ++a) {
      team.agent(a).InitStep();
      team.agent(a).PublishSeparators(team.wire(a), 0.0, 0);
      const AgentPhase p = team.agent(a).phase();
      EXPECT_GE(static_cast<int>(p), static_cast<int>(last[static_cast<std::size_t>(a)])) << "robot " << a << " went back";
      last[static_cast<std::size_t>(a)] = p;
      saw_chordal[static_cast<std::size_t>(a)] = saw_chordal[static_cast<std::size_t>(a)] || p == AgentPhase::kChordal;
      all_ready = all_ready && team.agent(a).ready();
    }
    if (all_ready) break;
    for (int a = 0; a < 3; ++a) team.Deliver(a);
  }
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(team.agent(a).phase(), AgentPhase::kOptimising) << "robot " << a;
    EXPECT_TRUE(team.agent(a).ready()) << "robot " << a;
    EXPECT_TRUE(saw_chordal[static_cast<std::size_t>(a)]) << "robot " << a << " skipped the chordal stages";
  }
  // The spanning tree and warm starts have no chordal phase.
  options.init = InitMethod::kSpanningTree;
  HandTeam tree(s.graph, partition, options, 11);
  tree.InitializeAll();
  EXPECT_EQ(tree.agent(0).phase(), AgentPhase::kOptimising);
  EXPECT_EQ(tree.agent(1).phase(), AgentPhase::kAligning);
  EXPECT_EQ(AgentPhaseName(AgentPhase::kChordal), "chordal");
}

TEST(AgentAlignment, JoinsThroughTheShallowestNeighboursAndWaitsBrieflyForThem) {
  // Process executors deliver in any order: a robot that heard only a deeper neighbour waits
  // alignment_wait for a shallower one (as breadth-first rounds would use), then joins anyway.
  const ExactScenario s = MakeExactScenario(3);
  const Partition partition = PartitionGraph(s.graph, 0);
  const AgentOptions options;
  HandTeam ref(s.graph, partition, options, 11);
  ref.InitializeAll();
  ref.AlignByRounds();
  ASSERT_EQ(ref.agent(0).tree_depth(), 0);
  ASSERT_EQ(ref.agent(1).tree_depth(), 1);
  ASSERT_EQ(ref.agent(2).tree_depth(), 2);
  ref.agent(2).PublishSeparators(ref.wire(2), 0.0, 0);
  const SeparatorMessage from_two = ref.wire(2).separators.back();  // aligned, depth 2
  const double wait = options.alignment_wait;
  {
    SCOPED_TRACE("robot 0 answers within the wait");
    HandTeam team(s.graph, partition, options, 11);
    team.InitializeAll();
    team.agent(1).OnSeparators(from_two);
    EXPECT_FALSE(team.agent(1).InitStep(0.0));
    EXPECT_FALSE(team.agent(1).InitStep(0.5 * wait));
    EXPECT_FALSE(team.agent(1).aligned());
    team.agent(0).PublishSeparators(team.wire(0), 0.6 * wait, 0);
    team.Deliver(0);
    EXPECT_TRUE(team.agent(1).InitStep(0.6 * wait));
    EXPECT_TRUE(team.agent(1).aligned());
    EXPECT_EQ(team.agent(1).tree_depth(), 1) << "through robot 0, not robot 2";
  }
  {
    SCOPED_TRACE("nobody shallower answers");
    HandTeam team(s.graph, partition, options, 11);
    team.InitializeAll();
    team.agent(1).OnSeparators(from_two);
    EXPECT_FALSE(team.agent(1).InitStep(0.0));
    EXPECT_TRUE(team.agent(1).InitStep(1.1 * wait));
    EXPECT_TRUE(team.agent(1).aligned());
    EXPECT_EQ(team.agent(1).tree_depth(), 2);
    Matrix joined, reference;
    team.agent(1).CopyState(&joined);
    ref.agent(1).CopyState(&reference);
    EXPECT_LE((joined - reference).cwiseAbs().maxCoeff(), 1e-6)
        << "robot 2's values are exact, so is the join through them";
  }
}

TEST(AgentAlignment, OdometryInitKeepsEachRobotInItsOwnFrame) {
  const ExactScenario s = MakeExactScenario(3);
  AgentOptions options;
  options.init = InitMethod::kOdometry;
  HandTeam team(s.graph, PartitionGraph(s.graph, 0), options, 11);
  team.InitializeAll();
  for (int a = 0; a < 3; ++a) EXPECT_TRUE(team.agent(a).aligned()) << "robot " << a;
  // Robot 1's first pose sits at the identity of its own frame, not at its true place.
  EXPECT_GT(team.FrameError(s.truth).second, kMisalignment);
}

/// Rotates and shifts measurement e far from the truth.
void Corrupt(Measurements* ms, std::size_t e) {
  RelativeMeasurement& m = (*ms)[e];
  m.R = m.R * RotationFromQuaternion(Eigen::Quaterniond(Eigen::AngleAxisd(kPi / 2.0, Eigen::Vector3d::UnitZ())));
  m.t += Vector::Constant(3, 4.0);
}

TEST(AgentAlignment, OneWrongInterRobotClosureDoesNotBreakTheAlignment) {
  const ExactScenario s = MakeExactScenario(3);
  const Partition partition = PartitionGraph(s.graph, 0);
  const std::vector<std::size_t> closures = EdgesBetween(s.graph, partition, 0, 1);
  ASSERT_GE(closures.size(), 3u) << "need several closures between robots 0 and 1";
  // Corrupt the first one: the candidate that a tie-break or "take the first" rule would pick.
  Measurements ms = s.graph.measurements();
  Corrupt(&ms, closures.front());
  const PoseGraph graph(3, s.graph.ids(), ms);
  HandTeam team(graph, partition, AgentOptions{}, 11);
  team.InitializeAll();
  team.AlignByRounds();
  for (int a = 0; a < 3; ++a) ASSERT_TRUE(team.agent(a).ready()) << "robot " << a;
  const auto [rot, trans] = team.FrameError(s.truth);
  EXPECT_LE(rot, kExactAlignment);
  EXPECT_LE(trans, kExactAlignment);
}

TEST(AgentAlignment, AWrongClosureAloneDoesMisalign) {
  // Control for the test above: with the bad closure as the only link, the frame is wrong, so the
  // check there can fail.
  const ExactScenario s = MakeExactScenario(3);
  const Partition partition = PartitionGraph(s.graph, 0);
  const std::vector<std::size_t> closures = EdgesBetween(s.graph, partition, 0, 1);
  ASSERT_GE(closures.size(), 2u);
  Measurements ms;
  std::size_t bad = 0;
  for (std::size_t e = 0; e < s.graph.num_measurements(); ++e) {
    if (e == closures.front()) bad = ms.size();
    if (e == closures.front() || std::find(closures.begin(), closures.end(), e) == closures.end())
      ms.push_back(s.graph.measurements()[e]);
  }
  Corrupt(&ms, bad);
  const PoseGraph graph(3, s.graph.ids(), ms);
  HandTeam team(graph, partition, AgentOptions{}, 11);
  team.InitializeAll();
  team.AlignByRounds();
  ASSERT_TRUE(team.agent(1).ready());
  EXPECT_GT(team.FrameError(s.truth).second, kMisalignment);
}

TEST(ChooseByAgreement, PicksTheCandidateMostOthersAgreeWith) {
  std::vector<Pose> candidates;
  Pose outlier = Pose::Identity(3);
  outlier.t << 5.0, 0.0, 0.0;
  candidates.push_back(outlier);
  for (int k = 0; k < 3; ++k) {
    Pose p = Pose::Identity(3);
    p.R = RotationFromQuaternion(Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * k, Eigen::Vector3d::UnitX())));
    p.t << 1.0, 2.0 + 0.05 * k, 3.0;
    candidates.push_back(p);
  }
  const std::size_t pick = ChooseByAgreement(candidates, 10.0 * kPi / 180.0, 0.5);
  EXPECT_GE(pick, 1u);
  // Two disagreeing candidates: a tie, the first wins.
  EXPECT_EQ(ChooseByAgreement({candidates[0], candidates[1]}, 0.1, 0.5), 0u);
}

TEST(AgentAlignment, LateRobotJoinsTheNeighboursLiftedFrameOnceTheyMoved) {
  // Robot 1 joins by the spanning tree; then the team's lifted frame turns (an orthogonal Q of
  // R^r acting on robot 0, which leaves the cost of a consistent team unchanged: optimising
  // robots drift like this out of the lift's column space). A robot 1 that joins now must land in
  // the turned frame (Q times where it joined before), not in the lift's.
  PairFixture f(TerminationOptions());
  HandTeam& team = f.team;
  team.InitializeAll();
  team.AlignByRounds();
  ASSERT_TRUE(team.agent(1).ready());
  Matrix X0, X1;
  team.agent(0).CopyState(&X0);
  team.agent(1).CopyState(&X1);
  std::mt19937 rng(3);
  std::normal_distribution<double> normal;
  Matrix G(kRank, kRank);
  for (Index i = 0; i < G.size(); ++i) G.data()[i] = normal(rng);
  const Matrix Q = Eigen::HouseholderQR<Matrix>(G).householderQ();
  team.agent(0).SetState(Q * X0);
  Agent late(team.views[1], 2, TerminationOptions(), team.lift);
  std::string error;
  ASSERT_TRUE(late.Initialize(nullptr, &error)) << error;
  team.agent(0).PublishSeparators(team.wire(0), 0.0, 0);
  for (const SeparatorMessage& m : team.wire(0).separators) late.OnSeparators(m);
  team.wire(0).separators.clear();
  ASSERT_TRUE(late.TryAlign());
  Matrix X1_late;
  late.CopyState(&X1_late);
  const double moved = (Q * X1 - X1).norm();
  ASSERT_GT(moved, 1.0) << "Q must move the frame, or the test shows nothing";
  // Up to the noise of the closures (a rotation fit instead of the trajectory fit of the first join).
  EXPECT_LT((X1_late - Q * X1).norm(), 2e-2 * moved) << "joined another lifted frame than its neighbour's";
  // Every pose block of the late robot is still a lifted pose: Y^T Y = I.
  const Index b = f.graph.dim() + 1;
  for (Index k = 0; k < X1_late.cols() / b; ++k) {
    const Matrix Y = X1_late.middleCols(k * b, f.graph.dim());
    EXPECT_LT((Y.transpose() * Y - Matrix::Identity(f.graph.dim(), f.graph.dim())).norm(), 1e-9);
  }
}

}  // namespace
}  // namespace asapp::testing
