// The hand-driven team of the agent tests (agent_test.cc, agent_termination_test.cc): agents over
// one graph, a recording transport per robot, delivery and the clock in the test's hands.
#ifndef ASAPP_TESTS_AGENT_HAND_TEAM_H_
#define ASAPP_TESTS_AGENT_HAND_TEAM_H_

#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "asapp/agent/agent.h"
#include "asapp/geometry/lifted.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/partition.h"
#include "asapp/graph/simulation.h"
#include "testing/test_util.h"

namespace asapp {
namespace testing {

constexpr int kRank = 5;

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

inline ExactScenario MakeExactScenario(std::uint64_t seed) {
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


/// Two robots on tiny_3d (contiguous halves), initialised and aligned, with one status exchange.
struct PairFixture {
  explicit PairFixture(const AgentOptions& options)
      : graph(ReadG2o(testing::DataPath("tiny_3d.g2o"))), team(graph, PartitionContiguous(graph.num_poses(), 2), options, 5) {}
  PoseGraph graph;
  HandTeam team;
};

inline AgentOptions TerminationOptions() {
  AgentOptions o;
  o.grad_tol = 1e-4;
  o.convergence_checks = 3;
  o.peer_timeout = 1.0;
  o.step.step = 0.5;
  return o;
}

}  // namespace testing
}  // namespace asapp

#endif  // ASAPP_TESTS_AGENT_HAND_TEAM_H_
