// The robots' asynchronous GNC-TLS (--robust gnc-tls, agent/robust_weights.h) end to end: on a
// small graph with planted outliers the sim executor (deterministic) rejects exactly the planted
// edges and ends at the certified optimum of the graph without them, every shared edge's two ends
// agree on the owner's weight, a clean graph keeps every edge; threads reject the planted edges
// (every planted edge, precision bounded), with the stages in the team's rounds (their default)
// and in the asynchronous loop (--gnc-stages loop). MPI and LCM runs: tests/mpi/mpi_solve_test.cc and
// tests/transport/lcm_robust_test.cc.
#include <gtest/gtest.h>

#include <set>

#include "asapp/engine/executors.h"
#include "asapp/geometry/lifted.h"
#include "asapp/graph/partition.h"
#include "engine/agent_setup.h"
#include "asapp/geometry/rotation.h"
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

// The stages' weighted problems solved by the team's rounds (engine/team_gnc_rounds.h), each
// robot still ending its own stages: deterministic on threads (the rounds run in one thread), so
// exact here, at the inlier graph's optimum, with no asynchronous update at all.
TEST(RobustSolve, StagesInRoundsRejectExactlyThePlantedOutliers) {
  const PlantedOutliers corrupted = PlantOutliers(testing::CalibratedSurvey2D(80, 10, 7), 0.3, 1);
  const std::set<std::size_t> planted(corrupted.planted.begin(), corrupted.planted.end());
  const CertifySummary inliers = SolveCertified(testing::WithoutEdges(corrupted.graph, corrupted.planted), CertifyOptions{});
  ASSERT_TRUE(inliers.certified);
  SolveOptions threads = RobustOptionsFor(ExecutorKind::kThreads);
  ASSERT_TRUE(threads.GncStagesInRounds());  // the default there
  SolveOptions sim = RobustOptionsFor(ExecutorKind::kSim);
  sim.refine = TeamRefine::kRtr;
  ASSERT_TRUE(sim.GncStagesInRounds());
  for (const SolveOptions& o : {threads, sim}) {
    SCOPED_TRACE(ExecutorName(o.executor));
    const SolveResult r = SolveInProcess(corrupted.graph, o, nullptr);
    ASSERT_EQ(TerminationName(r.termination), "converged") << r.message;
    ExpectReportConsistent(corrupted.graph, r);
    EXPECT_EQ(r.robust.stages_in, "rounds") << r.refine.termination << " passes " << r.refine.gnc_passes;
    EXPECT_EQ(Rejected(r), planted);
    EXPECT_GT(r.robust.stages, 1);
    EXPECT_GT(r.refine.gnc_reweighs, 1) << "every stage end rebuilds the rounds' objective; refinement: " << r.refine.termination
                                        << ", passes " << r.refine.gnc_passes;
    EXPECT_GE(r.refine.gnc_passes, r.refine.gnc_reweighs);
    EXPECT_EQ(r.total_updates, 0u) << "the rounds finished the job";
    EXPECT_NEAR(r.lifted_cost, inliers.f_star, kInlierOptimumRel * inliers.f_star);
    if (o.executor == ExecutorKind::kThreads) {
      EXPECT_FALSE(r.robust.calibration_advised) << "information that matches the noise: no hint";
    }
  }
}

// Progress in rounds shows the weighted problem beside the plain one: the same cost while every
// weight is 1 (the first step), then below it once the planted edges are down-weighted; a run
// without --robust shows none.
TEST(RobustSolve, ProgressInRoundsShowsTheWeightedProblem) {
  const PlantedOutliers corrupted = PlantOutliers(testing::CalibratedSurvey2D(80, 10, 7), 0.3, 1);
  SolveOptions o = RobustOptionsFor(ExecutorKind::kThreads);
  o.progress_period = 1e-9;
  o.trace_period = 1e-9;
  std::vector<SolveProgress> seen;
  const SolveResult r = SolveInProcess(corrupted.graph, o, nullptr, [&seen](const SolveProgress& p) { seen.push_back(p); });
  ASSERT_EQ(TerminationName(r.termination), "converged") << r.message;
  ASSERT_GE(seen.size(), 2u);
  const SolveProgress& first = seen.front();
  ASSERT_GT(first.refine_iteration, 0);
  ASSERT_GE(first.weighted_cost, 0.0);
  EXPECT_EQ(first.gnc_rejected, 0);
  EXPECT_NEAR(first.weighted_cost, first.lifted_cost, 1e-9 * first.lifted_cost) << "every weight is 1 at the first step";
  EXPECT_NEAR(first.weighted_gradnorm, first.gradnorm, 1e-6 * first.gradnorm);
  const SolveProgress& last = seen.back();
  EXPECT_GT(last.gnc_rejected, 0);
  EXPECT_LT(last.weighted_cost, 0.5 * last.lifted_cost) << "the planted edges' cost is out of the weighted problem";

  SolveOptions plain = o;
  plain.robust.enabled = false;
  seen.clear();
  SolveInProcess(corrupted.graph, plain, nullptr, [&seen](const SolveProgress& p) { seen.push_back(p); });
  ASSERT_FALSE(seen.empty());
  for (const SolveProgress& p : seen) EXPECT_LT(p.weighted_cost, 0.0);
}

// Wrong closures only inside robot 0's poses: robots 1 and 2 find their own residuals inside
// the threshold at the end of the plain stage, but the team's are not, so they run the team's
// stages too (agent/robust_weights.h: a robot settling alone there kept a planted edge on CSAIL)
// and end with every weight 1, while robot 0 rejects exactly the wrong ones. Each robot counts
// its own stages.
TEST(RobustSolve, StagesInRoundsRunOnEveryRobotOfATeamWithOutliers) {
  const PoseGraph clean = testing::CalibratedSurvey2D(80, 10, 7);
  Measurements ms = clean.measurements();
  std::set<std::size_t> wrong;
  for (std::size_t e = 0; e < ms.size() && wrong.size() < 3; ++e) {
    RelativeMeasurement& m = ms[e];
    const bool closure = m.i + 1 != m.j && m.j + 1 != m.i;
    if (!closure || std::max(m.i, m.j) >= 20) continue;  // robot 0 of 3 owns poses 0..26
    m.t = m.t + Vector::Constant(2, 4.0);
    m.R = Rotation2D(1.5) * m.R;
    wrong.insert(e);
  }
  ASSERT_EQ(wrong.size(), 3u);
  const PoseGraph corrupted(2, clean.ids(), std::move(ms));
  const SolveResult r = SolveInProcess(corrupted, RobustOptionsFor(ExecutorKind::kThreads), nullptr);
  ASSERT_EQ(TerminationName(r.termination), "converged") << r.message;
  ExpectReportConsistent(corrupted, r);
  EXPECT_EQ(Rejected(r), wrong);
  ASSERT_EQ(r.robots.size(), 3u);
  for (std::size_t a = 0; a < r.robots.size(); ++a) {
    EXPECT_GT(r.robots[a].gnc_stage, 1u) << "robot " << a;
    EXPECT_EQ(r.robots[a].gnc_settled, 1u) << "robot " << a;
  }
}

// --gnc-calibrate: on information 20x more conservative than the noise a planted edge fits within
// the chi-square threshold (26 of 27 rejected); the team pools its kept residuals, restarts at
// 10x their 99th percentile and rejects exactly the planted edges. Without the flag nothing is
// calibrated.
TEST(RobustSolve, CalibrationRestartsAtTheKeptResidualsThreshold) {
  const PlantedOutliers corrupted = PlantOutliers(testing::WithInformationScaled(testing::CalibratedSurvey2D(300, 15, 7), 0.05), 0.1, 1);
  const std::set<std::size_t> planted(corrupted.planted.begin(), corrupted.planted.end());
  SolveOptions o = RobustOptionsFor(ExecutorKind::kThreads);
  const SolveResult plain = SolveInProcess(corrupted.graph, o, nullptr);
  ASSERT_EQ(TerminationName(plain.termination), "converged") << plain.message;
  EXPECT_FALSE(plain.robust.calibrated);
  EXPECT_TRUE(plain.robust.calibration_advised) << "the rule fires as a hint without the flag";
  EXPECT_GT(plain.robust.calibrated_threshold_sq, 0.0);
  EXPECT_LT(plain.robust.calibrated_threshold_sq, 0.5 * plain.robust.threshold_sq);
  EXPECT_NE(Rejected(plain), planted) << "at the default threshold a planted edge fits (the reason for the flag)";
  o.gnc_calibrate = true;
  const SolveResult r = SolveInProcess(corrupted.graph, o, nullptr);
  ASSERT_EQ(TerminationName(r.termination), "converged") << r.message;
  ExpectReportConsistent(corrupted.graph, r);
  EXPECT_TRUE(r.robust.calibrated);
  EXPECT_EQ(r.robust.threshold_sq, r.robust.calibrated_threshold_sq) << "the robots' final threshold is the calibrated one";
  EXPECT_LT(r.robust.calibrated_threshold_sq, 0.5 * plain.robust.threshold_sq);
  EXPECT_GT(r.robust.calibrated_threshold_sq, 0.0);
  EXPECT_EQ(Rejected(r), planted);
  // Refused where it cannot run: stages in the loop, or a threshold given.
  SolveOptions loop = o;
  loop.gnc_stages = GncStages::kLoop;
  std::string why;
  EXPECT_FALSE(loop.IsValid(&why));
  EXPECT_NE(why.find("--gnc-calibrate"), std::string::npos) << why;
  SolveOptions given = o;
  given.robust.threshold_sq = 5.0;
  EXPECT_FALSE(given.IsValid(&why));
}

// --gnc-stages loop keeps the asynchronous loop's first-order stages on threads. Threads are not
// deterministic there: before a robot's stage rule counted only neighbour statuses sent after its
// stage began, about one run in eight here lost a cluster of 7-12 inliers with the outliers
// (docs/DESIGN.md "Asynchronous GNC"); since then 40 of 40 runs were exact. The bound below still
// catches that failure while tolerating one stray.
TEST(RobustSolve, ThreadsLoopStagesRejectThePlantedOutliers) {
  const PlantedOutliers corrupted = PlantOutliers(testing::CalibratedSurvey2D(80, 10, 7), 0.3, 1);
  SolveOptions o = RobustOptionsFor(ExecutorKind::kThreads);
  o.gnc_stages = GncStages::kLoop;
  ASSERT_FALSE(o.GncStagesInRounds());
  const SolveResult r = SolveInProcess(corrupted.graph, o, nullptr);
  ASSERT_EQ(TerminationName(r.termination), "converged") << r.message;
  ExpectReportConsistent(corrupted.graph, r);
  EXPECT_EQ(r.robust.stages_in, "loop");
  EXPECT_EQ(r.refine.gnc_passes, 0);
  EXPECT_GT(r.total_updates, 0u);
  const std::set<std::size_t> rejected = Rejected(r);
  for (std::size_t e : corrupted.planted) EXPECT_EQ(rejected.count(e), 1u) << "planted edge " << e << " kept";
  EXPECT_LE(rejected.size(), corrupted.planted.size() + 2);
}

// The report counts the pieces the inliers leave: rejecting every edge between two robots' poses
// leaves their two trajectories unlinked (each robot's own odometry keeps it in one piece).
TEST(RobustSolve, TheReportCountsThePiecesTheKeptEdgesLeave) {
  Poses truth;
  const PoseGraph graph = testing::NoisySurvey2D(40, 10, 3, &truth);
  const Partition partition = PartitionGraph(graph, 2);
  const Matrix X = LiftPoses(truth, Matrix::Identity(2, 2));
  std::vector<double> weights(graph.num_measurements(), 1.0);
  SolveResult all;
  FinishRobustResult(graph, partition, weights, 1e-9, X, &all);
  EXPECT_EQ(all.robust.kept_components, 1u);
  std::size_t crossing = 0;
  for (std::size_t e = 0; e < weights.size(); ++e) {
    const RelativeMeasurement& m = graph.measurements()[e];
    if (partition.robot_of_pose[m.i] != partition.robot_of_pose[m.j]) {
      weights[e] = 0.0;
      ++crossing;
    }
  }
  ASSERT_GT(crossing, 0u);
  SolveResult cut;
  FinishRobustResult(graph, partition, weights, 1e-9, X, &cut);
  EXPECT_EQ(cut.robust.edges_rejected, crossing);
  EXPECT_EQ(cut.robust.kept_components, 2u);
}

TEST(RobustSolve, StagesInRoundsNeedTheTeamsRounds) {
  std::string why;
  SolveOptions mpi = RobustOptionsFor(ExecutorKind::kMpi);
  EXPECT_TRUE(mpi.GncStagesInRounds()) << "auto: mpi refines in rounds over its link";
  mpi.refine = TeamRefine::kNone;
  EXPECT_FALSE(mpi.GncStagesInRounds());
  mpi.gnc_stages = GncStages::kRounds;
  EXPECT_FALSE(mpi.IsValid(&why));
  EXPECT_NE(why.find("--gnc-stages rounds"), std::string::npos) << why;
  SolveOptions lcm = RobustOptionsFor(ExecutorKind::kLcm);
  EXPECT_TRUE(lcm.GncStagesInRounds()) << "auto: lcm refines in rounds over its lossy link";
  EXPECT_TRUE(lcm.IsValid(&why)) << why;
  lcm.drop_rate = 0.1;  // a simulated lossy network: the loop's stages, unless rtr is asked for
  EXPECT_FALSE(lcm.GncStagesInRounds());
  lcm.refine = TeamRefine::kRtr;
  EXPECT_TRUE(lcm.GncStagesInRounds());
  SolveOptions sim = RobustOptionsFor(ExecutorKind::kSim);  // sim does not refine unless asked
  EXPECT_FALSE(sim.GncStagesInRounds());
  SolveOptions plain = RobustOptionsFor(ExecutorKind::kThreads);
  plain.robust.enabled = false;
  EXPECT_FALSE(plain.GncStagesInRounds());
  plain.gnc_stages = GncStages::kRounds;
  EXPECT_FALSE(plain.IsValid(&why));
  SolveOptions lossy = RobustOptionsFor(ExecutorKind::kThreads);
  lossy.latency = 0.001;  // auto refines only without a simulated network
  EXPECT_FALSE(lossy.GncStagesInRounds());
  EXPECT_TRUE(ParseGncStages("rounds") == GncStages::kRounds);
  EXPECT_FALSE(ParseGncStages("round").has_value());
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
