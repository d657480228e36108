// Agents driven by hand: the test plays the network (a fake Transport that records what each robot
// publishes; the test decides what is delivered to whom, and when) and the clock (virtual times
// passed to Update / PublishStatus). Covers the spanning-tree alignment, its robustness to one bad
// loop closure, the termination test with a silent peer or a peer that announces done, and the
// message counters.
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

namespace asapp {
namespace {

constexpr double kExactAlignment = 1e-9;     // noise-free measurements: the frame is exact
constexpr double kMisalignment = 1e-2;       // a wrong frame is off by far more than this
constexpr int kRank = 5;
constexpr double kPi = 3.14159265358979323846;

/// Records publications; delivery is up to the test.
class RecordingTransport : public Transport {
 public:
  void PublishSeparators(const SeparatorMessage& m) override { separators.push_back(m); }
  void PublishStatus(const StatusMessage& s) override { statuses.push_back(s); }
  void Poll(MessageHandler&) override {}
  double Now() const override { return 0.0; }
  std::vector<SeparatorMessage> separators;
  std::vector<StatusMessage> statuses;
};

/// A team of agents over one graph, with one recording transport per robot.
struct HandTeam {
  HandTeam(const PoseGraph& g, const Partition& p, const AgentOptions& options, std::uint64_t seed) : graph(g), partition(p) {
    std::mt19937 rng(static_cast<std::mt19937::result_type>(seed));
    lift = RandomLift(kRank, graph.dim(), rng);
    for (int a = 0; a < partition.num_robots; ++a) {
      views.push_back(MakeRobotView(graph, partition, a));
      agents.push_back(std::make_unique<Agent>(views.back(), partition.num_robots, options, lift));
      wires.push_back(std::make_unique<RecordingTransport>());
    }
  }

  Agent& agent(int a) { return *agents[static_cast<std::size_t>(a)]; }
  RecordingTransport& wire(int a) { return *wires[static_cast<std::size_t>(a)]; }
  int size() const { return partition.num_robots; }

  void InitializeAll(const Poses* warm = nullptr) {
    for (auto& agent : agents) {
      std::string error;
      ASSERT_TRUE(agent->Initialize(warm, &error)) << error;
    }
  }

  /// Hands every recorded publication of `from` to its recipients (separators: neighbours; status:
  /// everyone else), unless the recipient is `deaf`; then clears the record.
  void Deliver(int from, int deaf = -1) {
    for (const SeparatorMessage& m : wire(from).separators)
      for (int to : views[static_cast<std::size_t>(from)].neighbours)
        if (to != deaf) agent(to).OnSeparators(m);
    for (const StatusMessage& s : wire(from).statuses)
      for (int to = 0; to < size(); ++to)
        if (to != from && to != deaf) agent(to).OnStatus(s);
    wire(from).separators.clear();
    wire(from).statuses.clear();
  }

  /// Spanning-tree rounds: every aligned robot publishes, messages are delivered, robots align.
  int AlignByRounds(double now = 0.0) {
    int rounds = 0;
    for (; rounds <= 2 * size(); ++rounds) {
      bool all_ready = true;
      for (int a = 0; a < size(); ++a) all_ready = all_ready && agent(a).ready();
      if (all_ready) break;
      for (int a = 0; a < size(); ++a) agent(a).PublishSeparators(wire(a), now, 0);
      for (int a = 0; a < size(); ++a) Deliver(a);
      for (int a = 0; a < size(); ++a) agent(a).TryAlign();
    }
    return rounds;
  }

  /// Worst rotation (rad) and translation error of every robot's poses against `truth` expressed in
  /// the frame of robot 0's first pose (the team frame).
  std::pair<double, double> FrameError(const Poses& truth) {
    const Pose origin_inv = truth[partition.poses_of_robot[0][0]].Inverse();
    double rot = 0.0, trans = 0.0;
    const Index b = graph.dim() + 1;
    Matrix X_a;
    for (int a = 0; a < size(); ++a) {
      agent(a).CopyState(&X_a);
      const auto& own = views[static_cast<std::size_t>(a)].own_poses;
      for (std::size_t k = 0; k < own.size(); ++k) {
        const Pose expected = origin_inv * truth[own[k]];
        const Matrix R = lift.transpose() * X_a.middleCols(static_cast<Index>(k) * b, graph.dim());
        const Vector t = lift.transpose() * X_a.col(static_cast<Index>(k) * b + graph.dim());
        rot = std::max(rot, (R - expected.R).norm());
        trans = std::max(trans, (t - expected.t).norm());
      }
    }
    return {rot, trans};
  }

  const PoseGraph& graph;
  Partition partition;
  Matrix lift;
  std::vector<RobotView> views;
  std::vector<std::unique_ptr<Agent>> agents;
  std::vector<std::unique_ptr<RecordingTransport>> wires;
};

/// Three robots side by side, every candidate loop closure kept, measurements replaced by the exact
/// relative poses of the ground truth.
struct ExactScenario {
  PoseGraph graph;
  Poses truth;
};

ExactScenario MakeExactScenario(std::uint64_t seed) {
  SimulationOptions o;
  o.robots = 3;
  o.poses_per_robot = 20;
  o.loop_closure_probability = 1.0;
  o.seed = seed;
  const SimulatedScenario s = SimulateScenario(o);
  Measurements exact = s.graph.measurements();
  for (RelativeMeasurement& m : exact) {
    const Pose rel = s.ground_truth[m.i].Inverse() * s.ground_truth[m.j];
    m.R = rel.R;
    m.t = rel.t;
  }
  return {PoseGraph(3, s.graph.ids(), exact), s.ground_truth};
}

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

/// Two robots on tiny_3d (contiguous halves), initialised and aligned, with one status exchange.
struct PairFixture {
  explicit PairFixture(const AgentOptions& options)
      : graph(ReadG2o(testing::DataPath("tiny_3d.g2o"))), team(graph, PartitionContiguous(graph.num_poses(), 2), options, 5) {}
  PoseGraph graph;
  HandTeam team;
};

AgentOptions TerminationOptions() {
  AgentOptions o;
  o.grad_tol = 1e-4;
  o.convergence_checks = 3;
  o.peer_timeout = 1.0;
  o.step.step = 0.5;
  return o;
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

TEST(AgentTermination, SilentPeerIsLeftOutAfterItsTimeout) {
  constexpr double kDt = 1e-3;           // one update per virtual millisecond
  constexpr int kStatusEvery = 20;       // a termination check every 20 ms
  constexpr double kSilenceAt = 0.05;
  PairFixture f(TerminationOptions());
  HandTeam& team = f.team;
  team.InitializeAll();
  team.AlignByRounds();
  ASSERT_TRUE(team.agent(0).ready() && team.agent(1).ready());
  // Both robots optimise and talk until robot 1 falls silent (and deaf).
  int step = 0;
  double t = 0.0, last_heard = -1.0;
  for (; t < kSilenceAt; t = ++step * kDt) {
    for (int a = 0; a < 2; ++a) {
      team.agent(a).Update(t, 0);
      team.agent(a).PublishSeparators(team.wire(a), t, 0);
      if (step % kStatusEvery == 0) team.agent(a).PublishStatus(team.wire(a), t);
    }
    if (step % kStatusEvery == 0) last_heard = t;  // robot 0 takes robot 1's status at its clock t
    team.Deliver(0);
    team.Deliver(1);
  }
  ASSERT_GT(team.agent(1).last_gradnorm(), TerminationOptions().grad_tol) << "robot 1 must fall silent unconverged";
  const SeparatorMessage last_separators = [&] {
    team.agent(1).PublishSeparators(team.wire(1), t, 0);
    SeparatorMessage m = team.wire(1).separators.back();
    team.wire(1).separators.clear();
    return m;
  }();
  const std::uint64_t updates_at_silence = team.agent(0).telemetry().updates;
  Matrix X_at_silence;
  team.agent(0).CopyState(&X_at_silence);

  double converged_at = -1.0, done_at = -1.0, smallest_gradnorm = team.agent(0).last_gradnorm();
  for (; t < last_heard + 3.0 * TerminationOptions().peer_timeout && done_at < 0.0; t = ++step * kDt) {
    team.agent(0).Update(t, 0);
    smallest_gradnorm = std::min(smallest_gradnorm, team.agent(0).last_gradnorm());
    if (converged_at < 0.0 && team.agent(0).last_gradnorm() < TerminationOptions().grad_tol) converged_at = t;
    if (step % kStatusEvery == 0) {
      team.agent(0).PublishStatus(team.wire(0), t);
      if (team.agent(0).done()) done_at = t;
    }
    team.wire(0).separators.clear();
    team.wire(0).statuses.clear();  // robot 1 hears nothing
  }
  ASSERT_GT(converged_at, 0.0) << "robot 0 never reached grad_tol on its last separators; smallest local gradnorm "
                                << smallest_gradnorm;
  ASSERT_GT(done_at, 0.0) << "robot 0 never concluded termination without its silent peer";
  ::testing::Test::RecordProperty("last_heard_s", std::to_string(last_heard));
  ::testing::Test::RecordProperty("converged_at_s", std::to_string(converged_at));
  ::testing::Test::RecordProperty("done_at_s", std::to_string(done_at));
  EXPECT_LT(converged_at, last_heard + TerminationOptions().peer_timeout)
      << "robot 0 must converge while it still waits for robot 1, or the timeout is not what ends the run";
  EXPECT_GT(done_at, last_heard + TerminationOptions().peer_timeout) << "left the peer out too early";
  EXPECT_LE(done_at, last_heard + TerminationOptions().peer_timeout + (TerminationOptions().convergence_checks + 1) *
                                                                           kStatusEvery * kDt + 1e-9);
  // It kept optimising, on robot 1's last separators.
  EXPECT_GT(team.agent(0).telemetry().updates, updates_at_silence);
  Matrix X_end;
  team.agent(0).CopyState(&X_end);
  EXPECT_GT((X_end - X_at_silence).norm(), 0.0);
  const LocalProblem& local = team.agent(0).problem();
  Matrix Xhat(kRank, 4 * local.num_neighbour_poses());
  for (Index k = 0; k < local.num_neighbour_poses(); ++k) {
    const auto it = std::find(last_separators.poses.begin(), last_separators.poses.end(), local.neighbour_poses()[k]);
    ASSERT_NE(it, last_separators.poses.end());
    Xhat.middleCols(4 * k, 4) = last_separators.values.middleCols(4 * (it - last_separators.poses.begin()), 4);
  }
  EXPECT_LT(local.RiemannianGradient(X_end, Xhat).norm(), TerminationOptions().grad_tol);
  EXPECT_FALSE(team.agent(1).done());
}

TEST(AgentTermination, ManyUpdatesOnStaleSeparatorsDoNotPassTheTest) {
  // Rounds of a long comm-period: 200 updates per robot on the same neighbour values, then one
  // exchange. The last local gradnorm of each round falls below grad_tol (the local problem is
  // solved), but the team is far from converged: the status must carry the gradnorm of the first
  // update after the exchange, and nobody may stop while that is above grad_tol.
  PairFixture f(TerminationOptions());
  HandTeam& team = f.team;
  team.InitializeAll();
  team.AlignByRounds();
  ASSERT_TRUE(team.agent(0).ready() && team.agent(1).ready());
  bool last_fell_below = false;
  double t = 0.0;
  for (int round = 0; round < 3; ++round) {
    double first = 0.0;
    for (int k = 0; k < 200; ++k) {
      t += 1e-3;
      for (int a = 0; a < 2; ++a) team.agent(a).Update(t, 0);
      if (k == 0) first = team.agent(0).last_gradnorm();
      if (k % 20 == 19)
        for (int a = 0; a < 2; ++a) {
          team.agent(a).PublishStatus(team.wire(a), t);
          team.wire(a).separators.clear();
        }
      for (int a = 0; a < 2; ++a) team.Deliver(a);  // statuses only: separators wait for the exchange
    }
    ASSERT_GT(first, 10.0 * TerminationOptions().grad_tol) << "the scenario must start each round far from converged";
    last_fell_below = last_fell_below || team.agent(0).last_gradnorm() < TerminationOptions().grad_tol;
    EXPECT_EQ(team.agent(0).fresh_gradnorm(), first) << "round " << round;
    EXPECT_FALSE(team.agent(0).done() || team.agent(1).done()) << "stopped on stale values in round " << round;
    for (int a = 0; a < 2; ++a) {
      team.agent(a).PublishSeparators(team.wire(a), t, 0);
      team.agent(a).PublishStatus(team.wire(a), t);
      EXPECT_GE(team.wire(a).statuses.back().gradnorm, team.agent(a).fresh_gradnorm());
    }
    team.Deliver(0);
    team.Deliver(1);
  }
  EXPECT_TRUE(last_fell_below) << "the local problem should be solved within a round, or the test shows nothing";
}

TEST(AgentIdle, CountsUpdatesThatFoundNoNewNeighbourValues) {
  // The rate-0 loop idles on this count; it must reset when a neighbour's values change.
  PairFixture f(TerminationOptions());
  HandTeam& team = f.team;
  team.InitializeAll();
  team.AlignByRounds();
  ASSERT_TRUE(team.agent(0).ready());
  team.agent(0).Update(1.0, 0);
  EXPECT_EQ(team.agent(0).updates_on_same_values(), 0) << "first update: values just arrived";
  team.agent(0).Update(1.1, 0);
  team.agent(0).Update(1.2, 0);
  EXPECT_EQ(team.agent(0).updates_on_same_values(), 2);
  EXPECT_EQ(team.agent(0).updates_on_current_values(), 3) << "nothing new: the next update reads the same values";
  team.agent(1).Update(1.3, 0);
  team.agent(1).PublishSeparators(team.wire(1), 1.3, 0);
  team.Deliver(1);
  EXPECT_EQ(team.agent(0).updates_on_current_values(), 0) << "new values wait for the next update";
  team.agent(0).Update(1.4, 0);
  EXPECT_EQ(team.agent(0).updates_on_same_values(), 0) << "robot 1 moved and published";
  team.agent(0).Update(1.5, 0);
  EXPECT_EQ(team.agent(0).updates_on_same_values(), 1);
}

TEST(AgentTermination, PeerAnnouncingDoneEndsTheRun) {
  PairFixture f(TerminationOptions());
  HandTeam& team = f.team;
  team.InitializeAll();
  team.AlignByRounds();
  ASSERT_TRUE(team.agent(0).ready());
  StatusMessage s;
  s.robot = 1;
  s.sequence = 5;
  s.send_time = 0.1;
  s.ready = true;
  s.gradnorm = 1.0;
  team.agent(0).OnStatus(s);
  team.agent(0).PublishStatus(team.wire(0), 0.1);
  EXPECT_FALSE(team.agent(0).done());
  // A reordered, older record saying done is ignored.
  StatusMessage old_done = s;
  old_done.sequence = 3;
  old_done.done = true;
  team.agent(0).OnStatus(old_done);
  team.agent(0).PublishStatus(team.wire(0), 0.12);
  EXPECT_FALSE(team.agent(0).done());
  StatusMessage done = s;
  done.sequence = 6;
  done.done = true;
  team.agent(0).OnStatus(done);
  team.agent(0).PublishStatus(team.wire(0), 0.14);
  EXPECT_FALSE(team.agent(0).done()) << "one done status (maybe forged) must not end the run";
  done.sequence = 7;  // the sender's next status confirms it
  team.agent(0).OnStatus(done);
  team.agent(0).PublishStatus(team.wire(0), 0.16);
  EXPECT_TRUE(team.agent(0).done());
  EXPECT_TRUE(team.wire(0).statuses.back().done) << "the robot passes the announcement on";
  // Robot 0's own gradnorm never passed: only the announcement ended it.
  EXPECT_FALSE(team.agent(0).last_gradnorm() < TerminationOptions().grad_tol);
}

TEST(AgentTelemetry, CountsMessagesAndBytesBothWays) {
  PairFixture f(TerminationOptions());
  HandTeam& team = f.team;
  team.InitializeAll();
  team.AlignByRounds();
  const AgentTelemetry before0 = team.agent(0).telemetry(), before1 = team.agent(1).telemetry();
  constexpr int kRounds = 7;
  std::size_t separator_bytes = 0, status_bytes = 0;
  for (int k = 0; k < kRounds; ++k) {
    const double t = 0.01 * (k + 1);
    team.agent(1).Update(t, 0);
    team.agent(1).PublishSeparators(team.wire(1), t, 0);
    team.agent(1).PublishStatus(team.wire(1), t);
    separator_bytes += team.wire(1).separators.back().ByteSize();
    status_bytes += team.wire(1).statuses.back().ByteSize();
    for (const SeparatorMessage& m : team.wire(1).separators) {
      EXPECT_EQ(std::vector<std::size_t>(m.poses.begin(), m.poses.end()), team.views[1].separators)
          << "only separator poses leave a robot";
    }
    team.Deliver(1);
  }
  const AgentTelemetry& t0 = team.agent(0).telemetry();
  const AgentTelemetry& t1 = team.agent(1).telemetry();
  EXPECT_EQ(t0.messages_received - before0.messages_received, 2u * kRounds);
  EXPECT_EQ(t0.bytes_received - before0.bytes_received, separator_bytes + status_bytes);
  EXPECT_EQ(t1.messages_sent - before1.messages_sent, 2u * kRounds);
  EXPECT_EQ(t1.bytes_sent - before1.bytes_sent, separator_bytes * team.views[1].neighbours.size() + status_bytes);
  EXPECT_EQ(t1.updates - before1.updates, static_cast<std::uint64_t>(kRounds));
  EXPECT_EQ(t0.messages_rejected, 0u);
  // A malformed message is counted as received and as rejected.
  SeparatorMessage bad;
  bad.robot = 1;
  bad.d = 7;
  team.agent(0).OnSeparators(bad);
  EXPECT_EQ(team.agent(0).telemetry().messages_rejected, 1u);
  EXPECT_EQ(team.agent(0).telemetry().messages_received - before0.messages_received, 2u * kRounds + 1);
}

TEST(AgentTelemetry, UnalignedRobotPublishesNothing) {
  const ExactScenario s = MakeExactScenario(3);
  HandTeam team(s.graph, PartitionGraph(s.graph, 0), AgentOptions{}, 11);
  team.InitializeAll();
  team.agent(2).PublishSeparators(team.wire(2), 0.0, 0);
  EXPECT_TRUE(team.wire(2).separators.empty()) << "a robot outside the team frame must not publish";
  EXPECT_EQ(team.agent(2).telemetry().messages_sent, 0u);
}

}  // namespace
}  // namespace asapp
