// SolveCertified end to end: certified optima of the bundled and a generated graph, checked by the
// tests' own cost evaluation (tests/testing/reference_cost) of the written solution; invariance to
// vertex renaming; the staircase climbing on a hard instance; a non-optimal critical point that is
// not certified.
#include "asapp/solver/certifying_solver.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>
#include <numeric>
#include <random>

#include "asapp/graph/g2o_io.h"
#include "asapp/problem/connection_laplacian.h"
#include "asapp/problem/evaluation.h"
#include "solver/solver_test_graphs.h"
#include "testing/reference_cost.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

constexpr double kSameOptimumTolerance = 1e-8;  // relative, one optimum reached two ways
constexpr double kPinnedTolerance = 1e-7;       // relative, against the pinned values below
constexpr double kBoundTolerance = 1e-8;        // relative suboptimality bound of a certified run

// Pinned certified optima (MLE cost, no factor 1/2) of the graphs made or bundled here.
constexpr double kTiny2dOptimum = 0.484927945417171;  // data/tiny_2d.g2o
constexpr double kTiny3dOptimum = 5.35349610672869;   // data/tiny_3d.g2o
constexpr double kSurveyOptimum = 22.0307198167906;   // NoisySurvey2D(60, 10, 2024)

// The tests' own evaluation: write the solution, read graph and solution with the reference reader.
double ReferenceCostOfSolution(const PoseGraph& graph, const Poses& poses, const std::string& dir) {
  const std::string graph_path = dir + "/graph.g2o", solution_path = dir + "/solution.g2o";
  WriteG2o(graph_path, graph);
  WriteG2o(solution_path, graph, poses);
  const testing::RefGraph g = testing::ReadReferenceGraph(graph_path);
  const testing::RefGraph s = testing::ReadReferenceGraph(solution_path);
  return testing::ReferenceCost(g, s.vertices);
}

void ExpectCertifiedOptimum(const PoseGraph& graph, double pinned, const std::string& dir) {
  const CertifySummary s = SolveCertified(graph, CertifyOptions{});
  ASSERT_TRUE(s.certified) << s.FullReport();
  EXPECT_EQ(s.termination, CertifyTerminationReason::kCertified);
  EXPECT_GE(s.lambda_min, -s.eta);
  EXPECT_EQ(s.poses.size(), graph.num_poses());
  testing::ExpectRelativeClose(s.f_star, ReferenceCostOfSolution(graph, s.poses, dir), 1e-10, "f* vs reference");
  testing::ExpectRelativeClose(s.f_star, MleCost(graph, s.poses), 1e-10, "f* vs MleCost");
  testing::ExpectRelativeClose(s.f_star, pinned, kPinnedTolerance, "f* vs pinned");
  EXPECT_GE(s.suboptimality_bound, 0.0);
  EXPECT_LE(s.suboptimality_bound, kBoundTolerance * s.f_star);
  EXPECT_LE(s.lifted_cost, s.f_star * (1.0 + 1e-12));
  for (const char* stage : {"build", "init", "optimise", "verify", "round"}) EXPECT_EQ(s.stages.count(stage), 1u);
}

TEST(SolveCertified, CertifiesTheBundledGraphs) {
  ExpectCertifiedOptimum(ReadG2o(testing::DataPath("tiny_2d.g2o")), kTiny2dOptimum, testing::TempDir());
  ExpectCertifiedOptimum(ReadG2o(testing::DataPath("tiny_3d.g2o")), kTiny3dOptimum, testing::TempDir());
}

// A file whose 6x6 information matrices are indefinite through large translation-rotation cross
// terms (while both blocks are positive definite) certifies, with the f* its blocks give: the
// pinned optimum of the same graph without the cross terms.
TEST(SolveCertified, IndefiniteCrossTermsGiveTheOptimumOfTheBlocks) {
  std::ifstream in(testing::DataPath("tiny_3d.g2o"));
  std::ostringstream planted;
  std::string line;
  int edges = 0;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::vector<std::string> f;
    for (std::string w; fields >> w;) f.push_back(w);
    if (!f.empty() && f[0] == "EDGE_SE3:QUAT") {
      ASSERT_EQ(f.size(), 31u) << line;
      // Upper-triangle entries (0,3), (1,4), (2,5) are fields 13, 19, 24; blocks are 100 I and 400 I,
      // so a cross term of 300 > sqrt(100 * 400) makes the matrix indefinite.
      for (int k : {13, 19, 24}) f[k] = (edges % 2 == 0) ? "300" : "-250";
      ++edges;
      for (std::size_t k = 0; k < f.size(); ++k) planted << (k ? " " : "") << f[k];
      planted << "\n";
    } else {
      planted << line << "\n";
    }
  }
  ASSERT_GT(edges, 0);
  std::vector<std::string> warnings;
  G2oReadOptions read;
  read.warn = [&warnings](const std::string& w) { warnings.push_back(w); };
  std::istringstream planted_in(planted.str());
  const PoseGraph graph = ReadG2o(planted_in, "planted.g2o", read);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find(std::to_string(edges) + " of " + std::to_string(edges) + " edges"), std::string::npos)
      << warnings[0];
  ExpectCertifiedOptimum(graph, kTiny3dOptimum, testing::TempDir());
}

TEST(SolveCertified, CertifiesAGenerated2DGraph) {
  ExpectCertifiedOptimum(testing::NoisySurvey2D(60, 10, 2024), kSurveyOptimum, testing::TempDir());
}

TEST(SolveCertified, RenamedFileWithShuffledIdsGivesTheSameOptimum) {
  const PoseGraph graph = testing::NoisySurvey2D(60, 10, 7);
  std::mt19937 rng(99);
  SCOPED_TRACE("seed 99");
  std::vector<std::size_t> perm(graph.num_poses());
  std::iota(perm.begin(), perm.end(), std::size_t{0});
  std::shuffle(perm.begin(), perm.end(), rng);
  // New id of old pose k: 1000 + 7 perm[k]; sorted by id, old pose k is index perm[k].
  std::vector<std::uint64_t> ids(graph.num_poses());
  for (std::size_t k = 0; k < ids.size(); ++k) ids[k] = 1000 + 7 * k;
  Measurements ms = graph.measurements();
  for (RelativeMeasurement& m : ms) {
    m.i = perm[m.i];
    m.j = perm[m.j];
  }
  const std::string dir = testing::TempDir();
  WriteG2o(dir + "/renamed_survey.g2o", PoseGraph(2, ids, ms));
  const PoseGraph renamed = ReadG2o(dir + "/renamed_survey.g2o");
  ASSERT_EQ(renamed.num_poses(), graph.num_poses());
  const CertifySummary a = SolveCertified(graph, CertifyOptions{});
  const CertifySummary b = SolveCertified(renamed, CertifyOptions{});
  ASSERT_TRUE(a.certified && b.certified);
  testing::ExpectRelativeClose(b.f_star, a.f_star, kSameOptimumTolerance, "renamed graph");
}

TEST(SolveCertified, HardInstanceClimbsTheStaircase) {
  const testing::TwistedRing ring = testing::MakeTwistedRing(20, 7);
  CertifyOptions options;
  options.initial_rank = 2;  // r0 = d
  options.max_rank = 6;
  const CertifySummary climbed = SolveCertified(ring.graph, options, &ring.twisted_start);
  ASSERT_TRUE(climbed.certified) << climbed.FullReport();
  EXPECT_GT(climbed.final_rank, 2);
  ASSERT_GE(climbed.staircase.size(), 2u);
  EXPECT_FALSE(climbed.staircase.front().certificate.certified);
  EXPECT_GT(climbed.staircase.front().escape_step, 0.0);
  EXPECT_LT(climbed.staircase.front().escape_cost, climbed.staircase.front().rtr.final_cost);
  const CertifySummary direct = SolveCertified(ring.graph, options);  // chordal start
  ASSERT_TRUE(direct.certified);
  testing::ExpectRelativeClose(climbed.f_star, direct.f_star, kSameOptimumTolerance, "climbed vs chordal start");
  EXPECT_LT(climbed.f_star, 0.5 * climbed.staircase.front().rtr.final_cost);
}

TEST(SolveCertified, NonOptimalCriticalPointIsNotCertified) {
  const testing::TwistedRing ring = testing::MakeTwistedRing(20, 7);
  CertifyOptions options;
  options.initial_rank = 2;
  options.max_rank = 2;  // no room to climb
  const CertifySummary s = SolveCertified(ring.graph, options, &ring.twisted_start);
  EXPECT_FALSE(s.certified);
  EXPECT_EQ(s.termination, CertifyTerminationReason::kMaxRankReached);
  EXPECT_LT(s.lambda_min, -s.eta);
  EXPECT_TRUE(std::isnan(s.suboptimality_bound));
  ASSERT_EQ(s.staircase.size(), 1u);
  // The rank-2 result is a critical point (RTR converged there) ...
  EXPECT_LE(s.gradient_norm, 1e-5);
  // ... whose certificate fails when tested directly too.
  const SparseMatrix Q = BuildConnectionLaplacian(2, 20, ring.graph.measurements());
  CertificateVerifier verifier(2, Q);
  const CertificateResult r = verifier.Verify(s.X);
  ASSERT_TRUE(r.converged);
  EXPECT_FALSE(r.certified);
  EXPECT_LT(r.lambda_min, -verifier.eta());
}

// An eta far too loose for the map's scale (the twisted point's negative eigenvalue passes it):
// the scale test (CertifyOptions::saddle_cost_relative, certifying_solver.h "Scale of eta") still
// sees the saddle and climbs to the optimum; with the test off, eta alone "certifies" the twist.
TEST(SolveCertified, ScaleTestEscapesASaddleThatALooseEtaPasses) {
  const testing::TwistedRing ring = testing::MakeTwistedRing(20, 7);
  CertifyOptions options;
  options.initial_rank = 2;
  options.max_rank = 6;
  options.certificate.eta_relative = 1e-6;
  const CertifySummary probe = SolveCertified(ring.graph, options, &ring.twisted_start);
  ASSERT_FALSE(probe.staircase.empty());
  const double lambda_twist = probe.staircase.front().certificate.lambda_min;
  ASSERT_LT(lambda_twist, 0.0);
  // eta_relative such that eta = 10 |lambda_twist|: the rank-2 test passes by eta.
  const SparseMatrix Q = BuildConnectionLaplacian(2, 20, ring.graph.measurements());
  options.certificate.eta_relative = 10.0 * -lambda_twist / CertificateScale(Q);

  CertifyOptions off = options;
  off.saddle_cost_relative = 0.0;
  const CertifySummary fooled = SolveCertified(ring.graph, off, &ring.twisted_start);
  ASSERT_TRUE(fooled.certified) << fooled.FullReport();
  EXPECT_EQ(fooled.final_rank, 2);
  EXPECT_LT(fooled.lambda_min, 0.0);
  EXPECT_GE(fooled.lambda_min, -fooled.eta);

  const CertifySummary scaled = SolveCertified(ring.graph, options, &ring.twisted_start);
  ASSERT_TRUE(scaled.certified) << scaled.FullReport();
  EXPECT_GT(scaled.final_rank, 2);
  EXPECT_GT(scaled.staircase.front().escape_step, 0.0);
  const CertifySummary direct = SolveCertified(ring.graph, CertifyOptions{});  // chordal start
  ASSERT_TRUE(direct.certified);
  testing::ExpectRelativeClose(scaled.f_star, direct.f_star, kSameOptimumTolerance, "scale test vs chordal start");
  EXPECT_LT(scaled.f_star, 0.5 * fooled.f_star);

  // The same with max_rank = 2: no room to climb, so no certificate (not the twist's false one).
  options.max_rank = 2;
  const CertifySummary capped = SolveCertified(ring.graph, options, &ring.twisted_start);
  EXPECT_FALSE(capped.certified);
  EXPECT_EQ(capped.termination, CertifyTerminationReason::kMaxRankReached);
}

TEST(SolveCertified, CallbackStopIsReportedAsNotCertified) {
  CertifyOptions options;
  options.callback = [](const CertifyProgress&) { return false; };
  const CertifySummary s = SolveCertified(testing::NoisySurvey2D(30, 6, 3), options);
  EXPECT_FALSE(s.certified);
  EXPECT_EQ(s.termination, CertifyTerminationReason::kUserStopped);
  EXPECT_EQ(s.poses.size(), 30u);
  EXPECT_NE(s.BriefReport().find("NOT certified"), std::string::npos);
}

TEST(SolveCertified, UnconvergedOptimizerIsNotCertified) {
  CertifyOptions options;
  options.rtr.max_iterations = 1;
  const CertifySummary s = SolveCertified(testing::NoisySurvey2D(30, 6, 4), options);
  EXPECT_FALSE(s.certified);
  EXPECT_EQ(s.termination, CertifyTerminationReason::kNotConverged);
  EXPECT_EQ(CertifyTerminationName(s.termination), "not_converged");
  EXPECT_TRUE(std::isnan(s.suboptimality_bound));
}

TEST(CertifyOptions, RejectsRanksOutOfOrder) {
  CertifyOptions o;
  std::string error;
  EXPECT_TRUE(o.IsValid(3, &error)) << error;
  o.initial_rank = 2;
  EXPECT_FALSE(o.IsValid(3, &error));
  EXPECT_NE(error.find("below d"), std::string::npos);
  o.initial_rank = 6;
  o.max_rank = 5;
  EXPECT_FALSE(o.IsValid(3, &error));
  EXPECT_NE(error.find("max rank"), std::string::npos);
}

}  // namespace
}  // namespace asapp
