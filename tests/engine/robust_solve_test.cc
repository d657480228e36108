// The robots' asynchronous GNC-TLS (--robust gnc-tls, agent/robust_weights.h) end to end: on a
// small graph with planted outliers the sim executor (deterministic) rejects exactly the planted
// edges and ends at the certified optimum of the graph without them, every shared edge's two ends
// agree on the owner's weight, a clean graph keeps every edge; threads reject the planted edges
// (every planted edge, precision bounded). MPI and LCM runs: tests/mpi/mpi_solve_test.cc and
// tests/transport/lcm_robust_test.cc.
#include <gtest/gtest.h>

#include <set>

#include "asapp/engine/executors.h"
#include "asapp/graph/outliers.h"
#include "asapp/solver/certifying_solver.h"
#include "solver/solver_test_graphs.h"

namespace asapp {
namespace {

constexpr double kInlierOptimumRel = 1e-3;  // weighted cost against the inlier graph's f* (weights floored at 1e-9, gradnorm 1e-4)

SolveOptions RobustOptionsFor(ExecutorKind executor) {
  SolveOptions o;
  o.executor = executor;
  o.robots = 3;
  o.robust.enabled = true;
  o.grad_tol = 1e-4;
  o.time_limit = 60.0;
  o.progress_period = 0.0;
  return o;
}

std::set<std::size_t> Rejected(const SolveResult& r) {
  std::set<std::size_t> out;
  for (std::size_t e = 0; e < r.robust.inliers.size(); ++e)
    if (!r.robust.inliers[e]) out.insert(e);
  return out;
}

void ExpectReportConsistent(const PoseGraph& g, const SolveResult& r) {
  ASSERT_EQ(r.robust.method, "gnc-tls");
  ASSERT_EQ(r.robust.weights.size(), g.num_measurements());
  ASSERT_EQ(r.robust.residuals_sq.size(), g.num_measurements());
  EXPECT_EQ(r.robust.edges_rejected, Rejected(r).size());
  EXPECT_EQ(r.robust.shared_weight_mismatches, 0u) << "both ends of a shared edge must hold the owner's weight";
  EXPECT_TRUE(r.robust.settled);
  EXPECT_GT(r.robust.threshold_sq, 0.0);
  for (std::size_t e = 0; e < g.num_measurements(); ++e) {
    EXPECT_GE(r.robust.weights[e], 0.0);
    EXPECT_LE(r.robust.weights[e], 1.0);
    const auto& m = g.measurements()[e];
    const bool odometry = m.i + 1 == m.j || m.j + 1 == m.i;
    if (odometry) {
      EXPECT_EQ(r.robust.weights[e], 1.0) << "odometry is trusted by default, edge " << e;
    }
  }
}

TEST(RobustSolve, SimRejectsExactlyThePlantedOutliersAndReachesTheInlierOptimum) {
  const PlantedOutliers corrupted = PlantOutliers(testing::CalibratedSurvey2D(80, 10, 7), 0.3, 1);
  ASSERT_FALSE(corrupted.planted.empty());
  const SolveResult r = SolveInProcess(corrupted.graph, RobustOptionsFor(ExecutorKind::kSim), nullptr);
  ASSERT_EQ(TerminationName(r.termination), "converged") << r.message;
  ExpectReportConsistent(corrupted.graph, r);
  const std::set<std::size_t> planted(corrupted.planted.begin(), corrupted.planted.end());
  EXPECT_EQ(Rejected(r), planted);
  EXPECT_GT(r.robust.stages, 0);
  EXPECT_GT(r.robust.refactorizations, 0u);
  const CertifySummary inliers = SolveCertified(testing::WithoutEdges(corrupted.graph, corrupted.planted), CertifyOptions{});
  ASSERT_TRUE(inliers.certified);
  EXPECT_NEAR(r.lifted_cost, inliers.f_star, kInlierOptimumRel * inliers.f_star);
}

TEST(RobustSolve, ACleanGraphKeepsEveryEdgeWithoutAStage) {
  const PoseGraph clean = testing::CalibratedSurvey2D(80, 10, 7);
  const SolveResult r = SolveInProcess(clean, RobustOptionsFor(ExecutorKind::kSim), nullptr);
  ASSERT_EQ(TerminationName(r.termination), "converged") << r.message;
  ExpectReportConsistent(clean, r);
  EXPECT_EQ(r.robust.edges_rejected, 0u);
  EXPECT_EQ(r.robust.stages, 0);
  EXPECT_EQ(r.robust.refactorizations, 0u);
}

TEST(RobustSolve, ThreadsRejectThePlantedOutliers) {
  const PlantedOutliers corrupted = PlantOutliers(testing::CalibratedSurvey2D(80, 10, 7), 0.3, 1);
  const SolveResult r = SolveInProcess(corrupted.graph, RobustOptionsFor(ExecutorKind::kThreads), nullptr);
  ASSERT_EQ(TerminationName(r.termination), "converged") << r.message;
  ExpectReportConsistent(corrupted.graph, r);
  // Every planted edge is rejected. Threads are not deterministic: before a robot's stage rule
  // counted only neighbour statuses sent after its stage began, about one run in eight here lost a
  // cluster of 7-12 inliers with the outliers (docs/DESIGN.md "Asynchronous GNC"); since then 40 of
  // 40 runs were exact. The bound below still catches that failure while tolerating one stray.
  const std::set<std::size_t> rejected = Rejected(r);
  for (std::size_t e : corrupted.planted) EXPECT_EQ(rejected.count(e), 1u) << "planted edge " << e << " kept";
  EXPECT_LE(rejected.size(), corrupted.planted.size() + 2);
}

TEST(RobustSolve, EveryExecutorTakesItAndBadOptionsAreRefused) {
  for (ExecutorKind e : {ExecutorKind::kSim, ExecutorKind::kThreads, ExecutorKind::kMpi, ExecutorKind::kLcm}) {
    SolveOptions o = RobustOptionsFor(e);
    std::string why;
    EXPECT_TRUE(o.IsValid(&why)) << why;
  }
  SolveOptions bad = RobustOptionsFor(ExecutorKind::kSim);
  bad.robust.mu_factor = 1.0;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("mu_factor"), std::string::npos) << why;
}

}  // namespace
}  // namespace asapp
