// The distributed chordal initialisation: block Jacobi among robots, exchanging only separator
// values, reaches the centralized chordal estimate (rotations relaxed, projected, then
// translations), anchored at robot 0's first pose; one robot alone solves it exactly.
#include <gtest/gtest.h>

#include <memory>

#include "asapp/agent/distributed_chordal.h"
#include "asapp/agent/local_initialization.h"
#include "asapp/geometry/rotation.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/engine/executors.h"
#include "asapp/problem/evaluation.h"
#include "asapp/solver/chordal_initialization.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

constexpr int kRank = 5;

struct JacobiRun {
  Poses estimate;  // global order
  int rounds = 0;
  bool finished = false;
};

/// Synchronous rounds: every robot publishes, every neighbour receives, every robot steps.
JacobiRun RunJacobi(const PoseGraph& graph, int robots, const ChordalOptions& options, int max_rounds) {
  const Partition partition = PartitionGraph(graph, graph.HasSymbolKeys() ? 0 : robots);
  std::vector<RobotView> views;
  std::vector<std::unique_ptr<DistributedChordal>> team;
  for (int a = 0; a < partition.num_robots; ++a) {
    views.push_back(MakeRobotView(graph, partition, a));
    team.push_back(std::make_unique<DistributedChordal>(views.back(), LocalChordalEstimate(views.back()), options));
    std::string error;
    EXPECT_TRUE(team.back()->Initialize(&error)) << error;
  }
  JacobiRun run;
  std::uint64_t sequence = 0;
  for (; run.rounds < max_rounds; ++run.rounds) {
    bool all = true;
    for (auto& r : team) all = all && r->finished();
    if (all) break;
    std::vector<SeparatorMessage> out(team.size());
    for (std::size_t a = 0; a < team.size(); ++a) {
      team[a]->FillMessage(kRank, &out[a]);
      out[a].robot = static_cast<int>(a);
      out[a].sequence = ++sequence;
    }
    for (std::size_t a = 0; a < team.size(); ++a)
      for (int b : views[a].neighbours)
        team[static_cast<std::size_t>(b)]->OnValues(out[a].robot, out[a].sequence, out[a].phase, out[a].poses,
                                                    out[a].values.topRows(graph.dim()));
    for (auto& r : team) r->Step();
  }
  run.finished = true;
  for (auto& r : team) run.finished = run.finished && r->finished();
  run.estimate.resize(graph.num_poses());
  for (std::size_t a = 0; a < team.size(); ++a) {
    const Poses own = team[a]->Estimate();
    for (std::size_t k = 0; k < own.size(); ++k) run.estimate[views[a].own_poses[k]] = own[k];
  }
  return run;
}

void ExpectClose(const Poses& a, const Poses& b, double rot_tol, double trans_tol) {
  ASSERT_EQ(a.size(), b.size());
  double rot = 0.0, trans = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    rot = std::max(rot, (a[k].R - b[k].R).norm());
    trans = std::max(trans, (a[k].t - b[k].t).norm());
  }
  EXPECT_LT(rot, rot_tol);
  EXPECT_LT(trans, trans_tol);
}

TEST(DistributedChordal, OneRobotIsTheCentralizedChordalEstimate) {
  const PoseGraph graph = ReadG2o(testing::DataPath("tiny_3d.g2o"));
  const JacobiRun run = RunJacobi(graph, 1, ChordalOptions{}, 10);
  ASSERT_TRUE(run.finished);
  const auto central = ChordalInitialization(graph.dim(), graph.num_poses(), graph.measurements());
  ASSERT_TRUE(central);
  ExpectClose(run.estimate, *central, 1e-9, 1e-9);
}

// Finish ends a robot's initialisation wherever it is: a robot of a team whose neighbours never
// answer (no Jacobi step can run) finishes with rotations in SO(d).
TEST(DistributedChordal, FinishEndsWithRotations) {
  const PoseGraph graph = ReadG2o(testing::DataPath("sim3_small/graph.g2o"));
  const Partition partition = PartitionGraph(graph, 0);
  const RobotView view = MakeRobotView(graph, partition, 1);
  DistributedChordal robot(view, LocalChordalEstimate(view));
  std::string error;
  ASSERT_TRUE(robot.Initialize(&error)) << error;
  robot.Step();
  ASSERT_FALSE(robot.finished());
  robot.Finish();
  EXPECT_TRUE(robot.finished());
  EXPECT_FALSE(robot.Step());
  const Poses estimate = robot.Estimate();
  ASSERT_EQ(estimate.size(), view.own_poses.size());
  for (const Pose& p : estimate) {
    EXPECT_LE((p.R.transpose() * p.R - Matrix::Identity(graph.dim(), graph.dim())).norm(), 1e-12);
    EXPECT_GT(p.R.determinant(), 0.0);
    EXPECT_TRUE(p.t.allFinite());
  }
}

// Through the agents (sim executor, rounds): each robot starts from its spanning-tree estimate,
// then block Jacobi. The team's initial cost is close to the centralized chordal estimate's and
// below the spanning tree's. It is not equal: robots project their rotations when their own
// changes settle, at different rounds, and the others then solve against projected values
// (measured on sim5: 1653 against 1512 centralized, the tree 2393; on sim3_small all three
// agree within 0.1%, so there it checks closeness only).
TEST(DistributedChordal, ATeamComesCloseToTheCentralizedChordalCost) {
  constexpr double kRelativeExcess = 0.15;
  for (const char* file : {"sim5/graph.g2o", "sim3_small/graph.g2o"}) {
    SCOPED_TRACE(file);
    const PoseGraph graph = ReadG2o(testing::DataPath(file));
    const auto central = ChordalInitialization(graph.dim(), graph.num_poses(), graph.measurements());
    ASSERT_TRUE(central);
    const double central_cost = MleCost(graph, *central);
    SolveOptions o;
    o.executor = ExecutorKind::kSim;
    o.robots = PartitionGraph(graph, 0).num_robots;
    o.time_limit = 1e-3;
    o.progress_period = 0.0;
    o.init = InitMethod::kChordal;
    const SolveResult chordal = SolveInProcess(graph, o, nullptr);
    ASSERT_NE(TerminationName(chordal.termination), "failed") << chordal.message;
    o.init = InitMethod::kSpanningTree;
    const SolveResult tree = SolveInProcess(graph, o, nullptr);
    ::testing::Test::RecordProperty(std::string("cost_") + file,
                                    std::to_string(chordal.initial_lifted_cost) + " central " + std::to_string(central_cost) +
                                        " tree " + std::to_string(tree.initial_lifted_cost) + " rounds " +
                                        std::to_string(chordal.init_rounds));
    EXPECT_LE(chordal.initial_lifted_cost, central_cost * (1.0 + kRelativeExcess));
    if (tree.initial_lifted_cost > central_cost * (1.0 + kRelativeExcess)) {
      EXPECT_LT(chordal.initial_lifted_cost, tree.initial_lifted_cost);
    }
    EXPECT_GT(chordal.init_messages, 0u);
    std::cout << file << ": chordal " << chordal.initial_lifted_cost << " central " << central_cost << " tree "
              << tree.initial_lifted_cost << " rounds " << chordal.init_rounds << "\n";
  }
}

}  // namespace
}  // namespace asapp
