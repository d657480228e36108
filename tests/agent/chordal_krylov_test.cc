// The Krylov mode of the distributed chordal initialisation: conjugate gradients over the robots'
// blocks solve each stage exactly, so the team's estimate is the centralized chordal estimate
// (ChordalInitialization), whatever the start; through the in-process executors the initial cost
// is that estimate's, where block Jacobi stops short of it.
#include <gtest/gtest.h>

#include <memory>

#include "asapp/agent/chordal_krylov.h"
#include "asapp/agent/local_initialization.h"
#include "asapp/engine/executors.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/problem/evaluation.h"
#include "asapp/solver/chordal_initialization.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

struct KrylovRun {
  Poses estimate;  // global order
  ChordalKrylovStats stats;
};

/// Each robot starts in its own frame (its local chordal estimate): CG does not need the tree.
KrylovRun RunKrylov(const PoseGraph& graph, int robots, const ChordalKrylovOptions& options) {
  const Partition partition = PartitionGraph(graph, graph.HasSymbolKeys() ? 0 : robots);
  std::vector<RobotView> views;
  for (int a = 0; a < partition.num_robots; ++a) views.push_back(MakeRobotView(graph, partition, a));
  std::vector<std::unique_ptr<DistributedChordal>> team;
  std::vector<DistributedChordal*> parts;
  std::vector<const RobotView*> view_ptrs;
  for (const RobotView& v : views) {
    team.push_back(std::make_unique<DistributedChordal>(v, LocalChordalEstimate(v)));
    std::string error;
    EXPECT_TRUE(team.back()->Initialize(&error)) << error;
    parts.push_back(team.back().get());
    view_ptrs.push_back(&v);
  }
  KrylovRun run;
  run.stats = SolveChordalByKrylov(parts, view_ptrs, options);
  run.estimate.resize(graph.num_poses());
  for (std::size_t a = 0; a < team.size(); ++a) {
    EXPECT_TRUE(team[a]->finished()) << "robot " << a;
    const Poses own = team[a]->Estimate();
    for (std::size_t k = 0; k < own.size(); ++k) run.estimate[views[a].own_poses[k]] = own[k];
  }
  return run;
}

double MaxDifference(const Poses& a, const Poses& b, bool rotations) {
  double worst = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k)
    worst = std::max(worst, rotations ? (a[k].R - b[k].R).norm() : (a[k].t - b[k].t).norm());
  return worst;
}

TEST(ChordalKrylov, TheTeamReachesTheCentralizedChordalEstimate) {
  for (const auto& [file, robots] : {std::pair<const char*, int>{"sim5/graph.g2o", 5}, {"sim3_small/graph.g2o", 3},
                                     {"tiny_3d.g2o", 2}}) {
    SCOPED_TRACE(file);
    const PoseGraph graph = ReadG2o(testing::DataPath(file));
    const auto central = ChordalInitialization(graph.dim(), graph.num_poses(), graph.measurements());
    ASSERT_TRUE(central);
    ChordalKrylovOptions options;
    options.relative_tol = 1e-12;
    const KrylovRun run = RunKrylov(graph, robots, options);
    // Robot 0's first pose is the team frame, as in the centralized estimate.
    EXPECT_LT(MaxDifference(run.estimate, *central, true), 1e-7);
    double extent = 1.0;
    for (const Pose& p : *central) extent = std::max(extent, p.t.norm());
    EXPECT_LT(MaxDifference(run.estimate, *central, false), 1e-7 * extent);
    for (int stage = 0; stage < 2; ++stage) {
      EXPECT_LE(run.stats.relative_residual[stage], 1e-12) << "stage " << stage;
      EXPECT_GT(run.stats.iterations[stage], 0) << "stage " << stage;
    }
    std::uint64_t messages = 0;
    for (std::uint64_t m : run.stats.messages_sent) messages += m;
    EXPECT_GT(messages, 0u);
  }
}

// A loose tolerance stops early: fewer iterations, a residual at the tolerance.
TEST(ChordalKrylov, StopsOnTheRelativeResidual) {
  const PoseGraph graph = ReadG2o(testing::DataPath("sim5/graph.g2o"));
  ChordalKrylovOptions tight, loose;
  tight.relative_tol = 1e-12;
  loose.relative_tol = 1e-3;
  const KrylovRun a = RunKrylov(graph, 5, tight), b = RunKrylov(graph, 5, loose);
  for (int stage = 0; stage < 2; ++stage) {
    EXPECT_LT(b.stats.iterations[stage], a.stats.iterations[stage]) << "stage " << stage;
    EXPECT_LE(b.stats.relative_residual[stage], 1e-3) << "stage " << stage;
  }
}

// Through the sim executor's rounds: the initial cost is the centralized chordal estimate's with
// --chordal-solver krylov; block Jacobi (sim5: 1653 against 1512) is kept selectable.
TEST(ChordalKrylov, InProcessInitialCostIsTheCentralizedChordalCost) {
  const PoseGraph graph = ReadG2o(testing::DataPath("sim5/graph.g2o"));
  const auto central = ChordalInitialization(graph.dim(), graph.num_poses(), graph.measurements());
  ASSERT_TRUE(central);
  const double central_cost = MleCost(graph, *central);
  SolveOptions o;
  o.executor = ExecutorKind::kSim;
  o.robots = 5;
  o.time_limit = 1e-3;
  o.progress_period = 0.0;
  o.init = InitMethod::kChordal;
  const SolveResult krylov = SolveInProcess(graph, o, nullptr);
  ASSERT_NE(TerminationName(krylov.termination), "failed") << krylov.message;
  EXPECT_NEAR(krylov.initial_lifted_cost, central_cost, 1e-6 * central_cost);
  EXPECT_GT(krylov.init_messages, 0u) << "the CG exchanges count as initialisation traffic";
  o.chordal_solver = ChordalSolver::kJacobi;
  const SolveResult jacobi = SolveInProcess(graph, o, nullptr);
  ASSERT_NE(TerminationName(jacobi.termination), "failed") << jacobi.message;
  EXPECT_GT(jacobi.initial_lifted_cost, krylov.initial_lifted_cost);
}

}  // namespace
}  // namespace asapp
