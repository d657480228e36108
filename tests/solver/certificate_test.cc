// The certificate S = Q - Lambda(X): the iterative lambda_min (shift-invert Lanczos) against a dense
// eigendecomposition of S, at certified optima and at points that are not optimal; S annihilates
// the optimum; eta is relative to max diag Q.
#include "asapp/solver/certificate.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "asapp/geometry/lifted.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/problem/connection_laplacian.h"
#include "asapp/solver/certifying_solver.h"
#include "asapp/solver/lifted_objective.h"
#include "solver/solver_test_graphs.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

// |lambda_lanczos - lambda_dense| <= kEigenTolerance * max diag Q (the scale eta is relative to).
constexpr double kEigenTolerance = 1e-9;
constexpr double kResidualTolerance = 1e-6;  // ||S v - lambda v|| / max diag Q

double DenseMinEigenvalue(const SparseMatrix& S) {
  const Eigen::SelfAdjointEigenSolver<Matrix> eig(Matrix(S), Eigen::EigenvaluesOnly);
  return eig.eigenvalues()(0);
}

void ExpectMatchesDense(int d, const SparseMatrix& Q, const Matrix& X) {
  CertificateVerifier verifier(d, Q);
  const CertificateResult r = verifier.Verify(X);
  ASSERT_TRUE(r.converged) << r.message;
  const SparseMatrix S = BuildCertificateMatrix(Q, ComputeLambdaBlocks(Q, X, d), d);
  const double scale = CertificateScale(Q);
  EXPECT_NEAR(r.lambda_min, DenseMinEigenvalue(S), kEigenTolerance * scale);
  EXPECT_EQ(r.certified, r.lambda_min >= -verifier.eta());
  ASSERT_EQ(r.eigenvector.size(), S.rows());
  EXPECT_NEAR(r.eigenvector.norm(), 1.0, 1e-12);
  EXPECT_LE((S * r.eigenvector - r.lambda_min * r.eigenvector).norm(), kResidualTolerance * scale);
}

TEST(CertificateVerifier, LambdaMinMatchesDenseEigendecompositionAtTheOptimum) {
  for (const char* name : {"tiny_2d.g2o", "tiny_3d.g2o"}) {
    SCOPED_TRACE(name);
    const PoseGraph graph = ReadG2o(testing::DataPath(name));
    const CertifySummary s = SolveCertified(graph, CertifyOptions{});
    ASSERT_TRUE(s.certified) << s.FullReport();
    const SparseMatrix Q = BuildConnectionLaplacian(graph.dim(), graph.num_poses(), graph.measurements());
    ExpectMatchesDense(graph.dim(), Q, s.X);
  }
  const PoseGraph survey = testing::NoisySurvey2D(30, 6, 51);
  const CertifySummary s = SolveCertified(survey, CertifyOptions{});
  ASSERT_TRUE(s.certified);
  ExpectMatchesDense(2, BuildConnectionLaplacian(2, 30, survey.measurements()), s.X);
}

TEST(CertificateVerifier, LambdaMinMatchesDenseEigendecompositionAwayFromTheOptimum) {
  // Random lifted points (S indefinite, the shift has to grow) and the twisted ring.
  const PoseGraph survey = testing::NoisySurvey2D(30, 6, 52);
  const SparseMatrix Q = BuildConnectionLaplacian(2, 30, survey.measurements());
  for (unsigned seed : {1u, 2u}) {
    std::mt19937 rng(seed);
    SCOPED_TRACE("seed " + std::to_string(seed));
    ExpectMatchesDense(2, Q, RandomLiftedPoint(3, 2, 30, rng));
  }
  const testing::TwistedRing ring = testing::MakeTwistedRing(16, 3);
  ExpectMatchesDense(2, BuildConnectionLaplacian(2, 16, ring.graph.measurements()), PosesToMatrix(ring.twisted_start));
}

TEST(CertificateMatrix, AnnihilatesTheCertifiedOptimum) {
  const PoseGraph graph = ReadG2o(testing::DataPath("tiny_3d.g2o"));
  const CertifySummary s = SolveCertified(graph, CertifyOptions{});
  ASSERT_TRUE(s.certified);
  const SparseMatrix Q = BuildConnectionLaplacian(3, graph.num_poses(), graph.measurements());
  const SparseMatrix S = BuildCertificateMatrix(Q, ComputeLambdaBlocks(Q, s.X, 3), 3);
  // X S = 0 is the first-order condition (the gradient 2 X S vanishes).
  EXPECT_LE((s.X * S).norm(), 1e-6 * CertificateScale(Q) * s.X.norm());
  // Assemble in the verifier's pattern gives the same matrix.
  CertificateVerifier verifier(3, Q);
  EXPECT_LE(Matrix(verifier.Assemble(ComputeLambdaBlocks(Q, s.X, 3), 0.0) - S).norm(), 1e-12 * Q.norm());
}

TEST(CertificateVerifier, EtaIsRelativeToTheLargestDiagonalEntryOfQ) {
  const PoseGraph graph = ReadG2o(testing::DataPath("tiny_2d.g2o"));
  const SparseMatrix Q = BuildConnectionLaplacian(2, graph.num_poses(), graph.measurements());
  CertificateOptions options;
  options.eta_relative = 1e-4;
  const CertificateVerifier verifier(2, Q, options);
  EXPECT_DOUBLE_EQ(verifier.eta(), 1e-4 * Q.diagonal().maxCoeff());
  EXPECT_DOUBLE_EQ(CertificateScale(Q), Q.diagonal().maxCoeff());
}

TEST(CertificateOptions, RejectsBadValues) {
  CertificateOptions o;
  std::string error;
  EXPECT_TRUE(o.IsValid(&error)) << error;
  o.eta_relative = 0.0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("eta_relative"), std::string::npos);
  o = CertificateOptions{};
  o.shift_growth = 1.0;
  EXPECT_FALSE(o.IsValid(&error));
  o = CertificateOptions{};
  o.lanczos_vectors = 2;
  EXPECT_FALSE(o.IsValid(&error));
}

}  // namespace
}  // namespace asapp
