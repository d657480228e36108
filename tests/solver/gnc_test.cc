// SolveRobustCertified (GNC-TLS) end to end: a clean graph loses no edge and costs one solve;
// planted outliers in 2D and 3D are flagged exactly and the result is the certified optimum of the
// graph without them; odometry is trusted unless robust_odometry; a graph whose rejected edges
// would disconnect it still gives one connected estimate; the weighted problem keeps the bridges.
#include "asapp/solver/gnc.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "asapp/geometry/rotation.h"
#include "asapp/graph/odometry.h"
#include "asapp/graph/outliers.h"
#include "asapp/graph/simulation.h"
#include "asapp/problem/evaluation.h"
#include "solver/solver_test_graphs.h"

namespace asapp {
namespace {

constexpr double kSamePoses = 1e-6;  // one optimum reached two ways (solver tolerances ~1e-10 in f)

// Largest difference of rotations (Frobenius) and translations between two estimates.
double MaxPoseDifference(const Poses& a, const Poses& b) {
  EXPECT_EQ(a.size(), b.size());
  double m = 0.0;
  for (std::size_t k = 0; k < a.size() && k < b.size(); ++k)
    m = std::max({m, (a[k].R - b[k].R).norm(), (a[k].t - b[k].t).norm()});
  return m;
}

std::vector<std::size_t> Rejected(const GncResult& r) {
  std::vector<std::size_t> e;
  for (std::size_t k = 0; k < r.inliers.size(); ++k)
    if (!r.inliers[k]) e.push_back(k);
  return e;
}

void ExpectConsistentResult(const PoseGraph& g, const GncResult& r) {
  ASSERT_EQ(r.weights.size(), g.num_measurements());
  ASSERT_EQ(r.residuals_sq.size(), g.num_measurements());
  ASSERT_EQ(r.poses.size(), g.num_poses());
  EXPECT_EQ(r.edges_rejected, Rejected(r).size());
  EXPECT_EQ(r.stages, static_cast<int>(r.history.size()));
  double tls = 0.0;
  for (std::size_t e = 0; e < g.num_measurements(); ++e) {
    EXPECT_GE(r.weights[e], 0.0);
    EXPECT_LE(r.weights[e], 1.0);
    if (r.trusted[e]) {
      EXPECT_EQ(r.weights[e], 1.0) << e;
    }
    tls += r.trusted[e] ? r.residuals_sq[e] : std::min(r.residuals_sq[e], r.threshold_sq);
  }
  EXPECT_NEAR(r.tls_cost, tls, 1e-9 * (1.0 + tls));
  const std::vector<double> r2 = EdgeResidualsSq(g.measurements(), r.poses);
  for (std::size_t e = 0; e < r2.size(); ++e) EXPECT_NEAR(r.residuals_sq[e], r2[e], 1e-12 * (1.0 + r2[e]));
}

TEST(Gnc, CleanGraphRejectsNothingInOneSolve) {
  const PoseGraph g = testing::NoisySurvey2D(60, 10, 2024);
  const GncResult r = SolveRobustCertified(g, GncOptions{}, CertifyOptions{});
  ExpectConsistentResult(g, r);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.stages, 1);
  EXPECT_EQ(r.edges_rejected, 0u);
  EXPECT_TRUE(r.final_solve.certified);
  std::size_t closures = 0;
  for (bool odometry : OdometryMask(g)) closures += odometry ? 0 : 1;
  EXPECT_EQ(r.threshold_sq, DefaultTlsThresholdSq(2, GncOptions{}.confidence, closures));
  const CertifySummary plain = SolveCertified(g, CertifyOptions{});
  EXPECT_LT(MaxPoseDifference(r.poses, plain.poses), 1e-12);
  EXPECT_NEAR(r.tls_cost, plain.f_star, 1e-9 * plain.f_star);
  // Also with every edge robust.
  GncOptions all;
  all.robust_odometry = true;
  const GncResult r_all = SolveRobustCertified(g, all, CertifyOptions{});
  EXPECT_EQ(r_all.edges_rejected, 0u);
  for (bool t : r_all.trusted) EXPECT_FALSE(t);
}

// Plants outliers in `clean`, runs GNC, and checks the flags and the recovered optimum.
void ExpectPlantedOutliersRecovered(const PoseGraph& clean, double fraction, std::uint64_t seed) {
  const PlantedOutliers corrupted = PlantOutliers(clean, fraction, seed);
  ASSERT_GT(corrupted.planted.size(), 2u);
  const GncResult r = SolveRobustCertified(corrupted.graph, GncOptions{}, CertifyOptions{});
  ExpectConsistentResult(corrupted.graph, r);
  EXPECT_TRUE(r.converged) << GncTerminationName(r.termination);
  EXPECT_TRUE(r.final_solve.certified);
  EXPECT_GT(r.stages, 2);
  EXPECT_EQ(Rejected(r), corrupted.planted);
  EXPECT_EQ(r.bridges, 0u);
  for (std::size_t e = 0; e < r.weights.size(); ++e)
    EXPECT_TRUE(r.weights[e] <= 1e-4 || r.weights[e] >= 1.0 - 1e-4) << e << ": " << r.weights[e];
  // The result is the certified optimum of the graph without the planted edges ...
  const PoseGraph inliers = testing::WithoutEdges(corrupted.graph, corrupted.planted);
  const CertifySummary reference = SolveCertified(inliers, CertifyOptions{});
  ASSERT_TRUE(reference.certified);
  EXPECT_LT(MaxPoseDifference(r.poses, reference.poses), kSamePoses);
  EXPECT_NEAR(r.final_solve.f_star, reference.f_star, 1e-8 * reference.f_star);
  // ... close to the clean graph's optimum (which also has the replaced closures' true values),
  // unlike least squares on the corrupted graph.
  const CertifySummary clean_optimum = SolveCertified(clean, CertifyOptions{});
  const CertifySummary corrupted_ls = SolveCertified(corrupted.graph, CertifyOptions{});
  const double gnc_error = MaxPoseDifference(r.poses, clean_optimum.poses);
  const double ls_error = MaxPoseDifference(corrupted_ls.poses, clean_optimum.poses);
  EXPECT_LT(10.0 * gnc_error, ls_error) << "GNC " << gnc_error << ", least squares " << ls_error;
  EXPECT_LT(10.0 * MleCost(clean, r.poses), MleCost(clean, corrupted_ls.poses));
}

TEST(Gnc, FlagsExactlyThePlantedOutliers2D) {
  ExpectPlantedOutliersRecovered(testing::CalibratedSurvey2D(80, 10, 7), 0.3, 1);
}

TEST(Gnc, FlagsExactlyThePlantedOutliers3D) {
  // One robot, so trusted odometry ties every closure to the rest: each planted edge is
  // identifiable. (With several robots a few inter-robot closures fix each robot's frame, and
  // random cross-robot outliers can outnumber them there; then TLS itself may prefer other edges.)
  SimulationOptions o;
  o.robots = 1;
  o.poses_per_robot = 100;
  o.seed = 4;
  ExpectPlantedOutliersRecovered(SimulateScenario(o).graph, 0.2, 2);
}

// The calibration (gnc.h "Calibration"): the survey with weights 10x below its noise's (as on
// intel, where the default threshold lies far above every inlier's residual), 20% planted
// outliers; pass 2 runs at 10 x the 99th percentile of pass 1's kept closures' r2 and flags
// exactly the planted edges. A graph whose weights match its noise keeps the default threshold.
// (That the calibration rescues intel is a benchmark result: docs/outliers-snapshot.md.)
TEST(Gnc, CalibratesAConservativeThresholdToTheAcceptedResiduals) {
  const PoseGraph calibrated_clean = testing::CalibratedSurvey2D(80, 10, 7);  // then 10x too cautious
  Measurements ms = calibrated_clean.measurements();
  for (RelativeMeasurement& m : ms) {
    m.kappa *= 0.1;
    m.tau *= 0.1;
  }
  const PoseGraph clean(2, calibrated_clean.ids(), std::move(ms));
  const PlantedOutliers corrupted = PlantOutliers(clean, 0.2, 2);
  const GncResult first = SolveRobustCertified(corrupted.graph, GncOptions{}, CertifyOptions{});  // off by default
  EXPECT_FALSE(first.calibrated);
  ASSERT_TRUE(first.converged);
  // cbar2_cal by hand: 10 x the 0.99 quantile (index floor(0.99 k)) of the kept closures' r2.
  std::vector<double> kept;
  for (std::size_t e = 0; e < first.residuals_sq.size(); ++e)
    if (!first.trusted[e] && first.inliers[e]) kept.push_back(first.residuals_sq[e]);
  std::sort(kept.begin(), kept.end());
  const double by_hand = 10.0 * kept[std::min(kept.size() - 1, static_cast<std::size_t>(0.99 * kept.size()))];
  EXPECT_DOUBLE_EQ(CalibratedThresholdSq(first, 10.0, 0.99, 20), by_hand);
  EXPECT_DOUBLE_EQ(first.calibrated_threshold_sq, by_hand) << "computed without the option too (the hint)";
  EXPECT_TRUE(first.calibration_advised);
  EXPECT_EQ(CalibratedThresholdSq(first, 10.0, 0.99, kept.size() + 1), 0.0) << "too few kept edges";

  GncOptions calibrate;
  calibrate.calibrate_threshold = true;
  const GncResult r = SolveRobustCertified(corrupted.graph, calibrate, CertifyOptions{});
  ExpectConsistentResult(corrupted.graph, r);
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_TRUE(r.calibrated);
  EXPECT_EQ(r.threshold_sq_default, first.threshold_sq);
  EXPECT_DOUBLE_EQ(r.calibrated_threshold_sq, by_hand);
  EXPECT_EQ(r.threshold_sq, r.calibrated_threshold_sq);
  EXPECT_LT(r.threshold_sq, 0.5 * r.threshold_sq_default);
  // Pass 1 is the uncalibrated run (deterministic: the same solves), pass 2 follows it.
  const auto pass_1 = std::count_if(r.history.begin(), r.history.end(), [](const GncStage& g) { return g.pass == 1; });
  EXPECT_EQ(static_cast<std::size_t>(pass_1), first.history.size());
  ASSERT_GT(r.history.size(), first.history.size());
  EXPECT_EQ(r.history.front().pass, 1);
  EXPECT_EQ(r.history.back().pass, 2);
  EXPECT_EQ(r.stages, static_cast<int>(r.history.size()));
  EXPECT_EQ(Rejected(r), corrupted.planted);
  EXPECT_TRUE(r.final_solve.certified);

  const PlantedOutliers calibrated = PlantOutliers(testing::CalibratedSurvey2D(80, 10, 7), 0.2, 2);
  const GncResult c = SolveRobustCertified(calibrated.graph, calibrate, CertifyOptions{});
  EXPECT_FALSE(c.calibrated);
  EXPECT_FALSE(c.calibration_advised);
  EXPECT_EQ(c.threshold_sq, c.threshold_sq_default);
  EXPECT_GE(c.calibrated_threshold_sq, 0.5 * c.threshold_sq_default);
  EXPECT_EQ(Rejected(c), calibrated.planted);
}

TEST(Gnc, OdometryIsTrustedUnlessRobustOdometry) {
  PoseGraph clean = testing::NoisySurvey2D(60, 10, 11);
  Measurements ms = clean.measurements();
  const std::size_t bad = 15;  // poses 15 -> 16, inside the second row
  ASSERT_TRUE(IsOdometryEdge(clean, ms[bad]));
  ms[bad].R = ms[bad].R * Rotation2D(M_PI / 2.0);
  const PoseGraph corrupted(2, clean.ids(), ms);

  const GncResult trusted = SolveRobustCertified(corrupted, GncOptions{}, CertifyOptions{});
  ExpectConsistentResult(corrupted, trusted);
  EXPECT_TRUE(trusted.trusted[bad]);
  EXPECT_EQ(trusted.weights[bad], 1.0);
  EXPECT_TRUE(trusted.inliers[bad]);

  GncOptions robust;
  robust.robust_odometry = true;
  const GncResult r = SolveRobustCertified(corrupted, robust, CertifyOptions{});
  ExpectConsistentResult(corrupted, r);
  EXPECT_TRUE(r.converged);
  EXPECT_FALSE(r.trusted[bad]);
  EXPECT_EQ(Rejected(r), std::vector<std::size_t>{bad});
  const CertifySummary reference = SolveCertified(testing::WithoutEdges(corrupted, {bad}), CertifyOptions{});
  EXPECT_LT(MaxPoseDifference(r.poses, reference.poses), kSamePoses);
}

TEST(Gnc, StopsAtMaxStagesWithoutBinaryWeights) {
  const PlantedOutliers corrupted = PlantOutliers(testing::NoisySurvey2D(60, 10, 3), 0.3, 5);
  GncOptions o;
  o.max_stages = 1;
  const GncResult r = SolveRobustCertified(corrupted.graph, o, CertifyOptions{});
  EXPECT_EQ(r.termination, GncTermination::kMaxStages);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.stages, 2);
  EXPECT_GT(r.mu_initial, 0.0);
  EXPECT_EQ(r.mu_final, r.mu_initial);
}

TEST(Gnc, RankCapClimbsTheStaircaseForAFinalSolveThatDidNotCertify) {
  // The twisted ring's start is a spurious minimum at rank 2 with every residual small: stage 0 is
  // final, so with the cap at rank 2 its uncertified solve is repeated with the full staircase.
  const testing::TwistedRing ring = testing::MakeTwistedRing(20, 7);
  CertifyOptions certify;
  certify.initial_rank = 2;
  GncOptions capped;
  capped.cap_intermediate_rank = true;
  capped.robust_odometry = true;
  const GncResult r = SolveRobustCertified(ring.graph, capped, certify, &ring.twisted_start);
  ExpectConsistentResult(ring.graph, r);
  ASSERT_EQ(r.history.size(), 2u);
  EXPECT_EQ(r.history[0].max_rank, 2);
  EXPECT_EQ(r.history[0].termination, CertifyTerminationReason::kMaxRankReached);
  EXPECT_EQ(r.history[1].stage, 0);
  EXPECT_EQ(r.history[1].max_rank, certify.max_rank);
  EXPECT_TRUE(r.final_solve.certified);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.edges_rejected, 0u);
  const CertifySummary plain = SolveCertified(ring.graph, certify, &ring.twisted_start);
  EXPECT_NEAR(r.final_solve.f_star, plain.f_star, 1e-8 * plain.f_star);
  // Without the cap the one solve climbs at once.
  GncOptions uncapped = capped;
  uncapped.cap_intermediate_rank = false;
  EXPECT_EQ(SolveRobustCertified(ring.graph, uncapped, certify, &ring.twisted_start).stages, 1);
}

TEST(Gnc, ATimeLimitStopsTheRun) {
  const PlantedOutliers corrupted = PlantOutliers(testing::CalibratedSurvey2D(60, 10, 3), 0.3, 5);
  CertifyOptions certify;
  certify.time_limit_s = 1e-9;
  const GncResult r = SolveRobustCertified(corrupted.graph, GncOptions{}, certify);
  EXPECT_EQ(r.termination, GncTermination::kTimeLimit);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.stages, 1);
}

TEST(WeightedMeasurements, ScalesDropsAndKeepsBridges) {
  // Triangle 0-1-2 and pose 3 hanging on (2, 3), (0, 3), (1, 3).
  Measurements ms;
  std::mt19937 rng(1);
  Poses truth(4, Pose::Identity(2));
  for (std::size_t k = 0; k < 4; ++k) truth[k].t << static_cast<double>(k), 0.5 * static_cast<double>(k % 2);
  for (auto [i, j] : {std::pair<std::size_t, std::size_t>{0, 1}, {1, 2}, {0, 2}, {2, 3}, {0, 3}, {1, 3}})
    ms.push_back(testing::NoisyMeasurement(truth[i], truth[j], i, j, 0.01, 0.01, 10.0, 4.0, rng));
  std::vector<std::size_t> bridges;
  const Measurements some = WeightedMeasurements(4, ms, {1.0, 1.0, 0.5, 0.0, 0.0, 0.25}, 1e-4, &bridges);
  ASSERT_EQ(some.size(), 4u);  // (2, 3) and (0, 3) dropped: (1, 3) connects pose 3
  EXPECT_TRUE(bridges.empty());
  EXPECT_EQ(some[2].kappa, 5.0);
  EXPECT_EQ(some[2].tau, 2.0);
  EXPECT_EQ(some[3].i, 1u);
  EXPECT_EQ(some[3].kappa, 2.5);
  // All three of pose 3's edges at (nearly) zero weight: the first is kept, at full information.
  const Measurements cut = WeightedMeasurements(4, ms, {1.0, 1.0, 1.0, 0.0, 1e-6, 0.0}, 1e-4, &bridges);
  ASSERT_EQ(cut.size(), 4u);
  EXPECT_EQ(bridges, std::vector<std::size_t>{3});
  EXPECT_EQ(cut[3].i, 2u);
  EXPECT_EQ(cut[3].j, 3u);
  EXPECT_EQ(cut[3].kappa, 10.0);
  EXPECT_EQ(PoseGraph(2, {0, 1, 2, 3}, cut).NumConnectedComponents(), 1u);
  // The solver copes, and meets the bridge exactly.
  const CertifySummary s = SolveCertified(2, 4, cut, CertifyOptions{});
  ASSERT_TRUE(s.certified);
  EXPECT_LT(EdgeResidualSq(ms[3], s.poses[2], s.poses[3]), 1e-12);
}

TEST(Gnc, CopesWhenRejectionWouldDisconnectTheGraph) {
  // Two stiff noisy rings of 8 poses (0..7, 8..15) joined by two weaker closures that disagree by
  // 120 degrees; every edge robust. At most one of them can be an inlier, and it must keep the rings
  // together.
  std::mt19937 rng(3);
  Poses truth(16, Pose::Identity(2));
  for (std::size_t k = 0; k < 16; ++k) {
    const double a = 2.0 * M_PI * static_cast<double>(k % 8) / 8.0;
    truth[k].R = Rotation2D(a + M_PI / 2.0);
    truth[k].t << 3.0 * std::cos(a) + (k < 8 ? 0.0 : 10.0), 3.0 * std::sin(a);
  }
  Measurements ms;
  for (std::size_t base : {std::size_t{0}, std::size_t{8}})
    for (std::size_t k = 0; k < 8; ++k) {
      ms.push_back(testing::NoisyMeasurement(truth[base + k], truth[base + (k + 1) % 8], base + k, base + (k + 1) % 8,
                                             0.005, 0.005, 1e4, 1e4, rng));
      if (k < 4)
        ms.push_back(testing::NoisyMeasurement(truth[base + k], truth[base + k + 4], base + k, base + k + 4, 0.005,
                                               0.005, 1e4, 1e4, rng));
    }
  const std::size_t cross_a = ms.size();
  ms.push_back(testing::NoisyMeasurement(truth[2], truth[14], 2, 14, 0.0, 0.0, 100.0, 100.0, rng));
  ms.back().R = ms.back().R * Rotation2D(M_PI / 3.0);
  ms.push_back(testing::NoisyMeasurement(truth[6], truth[10], 6, 10, 0.0, 0.0, 100.0, 100.0, rng));
  ms.back().R = ms.back().R * Rotation2D(-M_PI / 3.0);
  const PoseGraph g = testing::GraphOf(2, 16, ms);

  GncOptions o;
  o.robust_odometry = true;
  const GncResult r = SolveRobustCertified(g, o, CertifyOptions{});
  ExpectConsistentResult(g, r);
  EXPECT_TRUE(r.converged);
  EXPECT_TRUE(r.final_solve.certified);
  for (const Pose& p : r.poses) EXPECT_TRUE(p.R.allFinite() && p.t.allFinite());
  // Exactly one cross edge survives, met exactly (it is a cut edge); every ring edge is an inlier.
  EXPECT_EQ(r.edges_rejected, 1u);
  EXPECT_NE(r.inliers[cross_a], r.inliers[cross_a + 1]);
  // The two closures pull alike, so their weights fall to 0 in the same stage: the bridge ran.
  EXPECT_TRUE(std::any_of(r.history.begin(), r.history.end(), [](const GncStage& st) { return st.bridges > 0; }));
  const std::size_t kept = r.inliers[cross_a] ? cross_a : cross_a + 1;
  EXPECT_LT(r.residuals_sq[kept], 1e-10);
  // Each ring is its own optimum: ring 0 as solved alone, ring 1 up to the rigid motion of its first pose.
  Measurements ring0(ms.begin(), ms.begin() + 12), ring1;
  for (std::size_t e = 12; e < 24; ++e) {
    ring1.push_back(ms[e]);
    ring1.back().i -= 8;
    ring1.back().j -= 8;
  }
  const CertifySummary s0 = SolveCertified(2, 8, ring0, CertifyOptions{});
  const CertifySummary s1 = SolveCertified(2, 8, ring1, CertifyOptions{});
  Poses gnc0(r.poses.begin(), r.poses.begin() + 8), gnc1;
  const Pose inv8 = r.poses[8].Inverse();
  for (std::size_t k = 8; k < 16; ++k) gnc1.push_back(inv8 * r.poses[k]);
  EXPECT_LT(MaxPoseDifference(gnc0, s0.poses), kSamePoses);
  EXPECT_LT(MaxPoseDifference(gnc1, s1.poses), kSamePoses);
}

TEST(GncOptions, RejectsValuesOutOfRange) {
  std::string why;
  EXPECT_TRUE(GncOptions{}.IsValid(&why)) << why;
  auto invalid = [](auto change) {
    GncOptions o;
    change(o);
    std::string error;
    const bool ok = o.IsValid(&error);
    EXPECT_FALSE(error.empty());
    return !ok;
  };
  EXPECT_TRUE(invalid([](GncOptions& o) { o.threshold_sq = -1.0; }));
  EXPECT_TRUE(invalid([](GncOptions& o) { o.threshold_sq = std::nan(""); }));
  EXPECT_TRUE(invalid([](GncOptions& o) { o.confidence = 1.0; }));
  EXPECT_TRUE(invalid([](GncOptions& o) { o.confidence = 0.0; }));
  EXPECT_TRUE(invalid([](GncOptions& o) { o.mu_factor = 1.0; }));
  EXPECT_TRUE(invalid([](GncOptions& o) { o.max_stages = 0; }));
  EXPECT_TRUE(invalid([](GncOptions& o) { o.weight_tolerance = 0.5; }));
  GncOptions given;
  given.threshold_sq = 4.0;
  EXPECT_EQ(given.ThresholdSq(3, 10), 4.0);
  EXPECT_EQ(GncOptions{}.ThresholdSq(3, 10), DefaultTlsThresholdSq(3, GncOptions{}.confidence, 10));
}

}  // namespace
}  // namespace asapp
