// Rounding lifted iterates to SE(d) (rounding.h). An exactly rank-d point X = O L [R_1 t_1 ... R_n t_n]
// (L a random r x d Stiefel lift, O an optional r x r orthogonal factor) must give back the poses up
// to one global SE(d) transform. Both methods express the result in the anchor's frame, so the
// expected answer is exactly T_anchor^{-1} T_i.
#include "asapp/geometry/rounding.h"

#include <gtest/gtest.h>

#include <random>
#include <string>

#include "asapp/geometry/lifted.h"
#include "asapp/geometry/rotation.h"
#include "asapp/geometry/stiefel.h"
#include "geometry/geometry_test_util.h"

namespace asapp {
namespace {

using testing::SeedLabel;

constexpr double kTolerance = 1e-9;  // poses recovered through an SVD of a 5 x dn matrix
constexpr double kRotationTolerance = 1e-12;  // R^T R = I and det R = 1 of the output
constexpr int kTrials = 50;
constexpr std::size_t kPoses = 8;

enum class Method { kTopSubspace, kAnchor };

struct RoundingCase {
  int d;
  int r;
  Method method;
};

std::string CaseName(const ::testing::TestParamInfo<RoundingCase>& info) {
  return std::string(info.param.method == Method::kTopSubspace ? "TopSubspace" : "Anchor") + "D" +
         std::to_string(info.param.d) + "R" + std::to_string(info.param.r);
}

Poses Round(Method method, const Matrix& X, int d, Index anchor) {
  return method == Method::kTopSubspace ? RoundTopSubspace(X, d, anchor) : RoundWithAnchor(X, d, anchor);
}

// The poses re-expressed in the frame of pose `anchor`: T_anchor^{-1} T_i.
Poses InAnchorFrame(const Poses& poses, std::size_t anchor) {
  const Pose inv = poses[anchor].Inverse();
  Poses out;
  for (const Pose& p : poses) out.push_back(inv * p);
  return out;
}

// The reflection diag(1, ..., 1, -1) of size d.
Matrix Reflection(int d) {
  Matrix F = Matrix::Identity(d, d);
  F(d - 1, d - 1) = -1.0;
  return F;
}

// Every rounded rotation is in SO(d), and pose `anchor` is the identity.
void ExpectValidRounding(const Poses& rounded, int d, std::size_t anchor) {
  for (std::size_t k = 0; k < rounded.size(); ++k) {
    const Matrix& R = rounded[k].R;
    EXPECT_LE((R.transpose() * R - Matrix::Identity(d, d)).norm(), kRotationTolerance) << "pose " << k;
    EXPECT_NEAR(R.determinant(), 1.0, kRotationTolerance) << "pose " << k << " is not a rotation";
  }
  EXPECT_LE((rounded[anchor].R - Matrix::Identity(d, d)).norm(), kTolerance) << "anchor rotation";
  EXPECT_LE(rounded[anchor].t.norm(), kTolerance) << "anchor translation";
}

// Worst error of the relative poses T_i^{-1} T_j over all pairs.
double MaxRelativePoseError(const Poses& a, const Poses& b) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (std::size_t j = 0; j < a.size(); ++j) {
      const Pose ra = a[i].Inverse() * a[j], rb = b[i].Inverse() * b[j];
      worst = std::max({worst, (ra.R - rb.R).norm(), (ra.t - rb.t).norm()});
    }
  }
  return worst;
}

class RoundingExactness : public ::testing::TestWithParam<RoundingCase> {};

TEST_P(RoundingExactness, RecoversPosesOfARankDLift) {
  const auto [d, r, method] = GetParam();
  for (int trial = 0; trial < kTrials; ++trial) {
    const unsigned seed = 10u + static_cast<unsigned>(trial);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    const Poses truth = testing::RandomPoses(d, kPoses, rng, 5.0);
    const Matrix X = LiftPoses(truth, RandomLift(r, d, rng));
    for (std::size_t anchor : {std::size_t{0}, kPoses / 2, kPoses - 1}) {
      SCOPED_TRACE("anchor " + std::to_string(anchor));
      const Poses rounded = Round(method, X, d, static_cast<Index>(anchor));
      ASSERT_EQ(rounded.size(), kPoses);
      ExpectValidRounding(rounded, d, anchor);
      EXPECT_LE(testing::MaxPoseDifference(rounded, InAnchorFrame(truth, anchor)), kTolerance);
      EXPECT_LE(MaxRelativePoseError(rounded, truth), kTolerance);
    }
  }
}

// An extra orthogonal r x r factor on the left (any determinant) is a symmetry of the problem.
TEST_P(RoundingExactness, IsInvariantUnderALeftOrthogonalFactor) {
  const auto [d, r, method] = GetParam();
  for (int trial = 0; trial < kTrials; ++trial) {
    const unsigned seed = 100u + static_cast<unsigned>(trial);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    const Poses truth = testing::RandomPoses(d, kPoses, rng, 5.0);
    const Matrix O = testing::RandomOrthogonal(r, rng);
    const Matrix X = O * LiftPoses(truth, RandomLift(r, d, rng));
    const Poses rounded = Round(method, X, d, 0);
    ExpectValidRounding(rounded, d, 0);
    EXPECT_LE(testing::MaxPoseDifference(rounded, InAnchorFrame(truth, 0)), kTolerance) << "det O "
                                                                                         << O.determinant();
  }
}

// The lift composed with a reflection: the effective d x d part U_d^T X has blocks of det -1. The
// relative poses are still those of the truth (a reflection of the whole frame cancels in
// T_i^{-1} T_j), and the output must consist of rotations.
TEST_P(RoundingExactness, HandlesALiftThatIsAReflection) {
  const auto [d, r, method] = GetParam();
  for (int trial = 0; trial < kTrials; ++trial) {
    const unsigned seed = 200u + static_cast<unsigned>(trial);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    const Poses truth = testing::RandomPoses(d, kPoses, rng, 5.0);
    const Matrix L = RandomLift(r, d, rng) * Reflection(d);
    const Matrix X = LiftPoses(truth, L);
    const Poses rounded = Round(method, X, d, 1);
    ExpectValidRounding(rounded, d, 1);
    EXPECT_LE(MaxRelativePoseError(rounded, truth), kTolerance);
  }
}

// Rounding a point that is not of rank d still gives valid poses with the anchor at the identity.
TEST_P(RoundingExactness, GivesRotationsForAGenericLiftedPoint) {
  const auto [d, r, method] = GetParam();
  for (int trial = 0; trial < kTrials; ++trial) {
    const unsigned seed = 300u + static_cast<unsigned>(trial);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    const Matrix X = RandomLiftedPoint(r, d, static_cast<Index>(kPoses), rng);
    ExpectValidRounding(Round(method, X, d, 2), d, 2);
  }
}

// A rank-d point slightly perturbed: rounding is continuous, the error is of the size of the noise.
TEST_P(RoundingExactness, IsStableUnderSmallPerturbations) {
  const auto [d, r, method] = GetParam();
  constexpr double kNoise = 1e-6;
  for (int trial = 0; trial < kTrials; ++trial) {
    const unsigned seed = 400u + static_cast<unsigned>(trial);
    SCOPED_TRACE(SeedLabel(seed));
    std::mt19937 rng(seed);
    const Poses truth = testing::RandomPoses(d, kPoses, rng, 1.0);
    Matrix X = LiftPoses(truth, RandomLift(r, d, rng));
    X = ProjectToLifted(X + kNoise * testing::GaussianMatrix(X.rows(), X.cols(), rng), d);
    const Poses rounded = Round(method, X, d, 0);
    ExpectValidRounding(rounded, d, 0);
    EXPECT_LE(testing::MaxPoseDifference(rounded, InAnchorFrame(truth, 0)), 1e3 * kNoise);
  }
}

INSTANTIATE_TEST_SUITE_P(
    AllCases, RoundingExactness,
    ::testing::Values(RoundingCase{2, 2, Method::kTopSubspace}, RoundingCase{2, 5, Method::kTopSubspace},
                      RoundingCase{3, 3, Method::kTopSubspace}, RoundingCase{3, 5, Method::kTopSubspace},
                      RoundingCase{2, 2, Method::kAnchor}, RoundingCase{2, 5, Method::kAnchor},
                      RoundingCase{3, 3, Method::kAnchor}, RoundingCase{3, 5, Method::kAnchor}),
    CaseName);

// The pose matrix itself mirrored (r = d, F [R_i t_i] with F = diag(-1, 1, ...)): every block has
// det -1 unless the SVD basis happens to undo the mirror; either way all outputs are rotations.
TEST(RoundTopSubspace, ReturnsRotationsForAMirroredPoseMatrix) {
  std::mt19937 rng(500);
  SCOPED_TRACE(SeedLabel(500));
  for (int d : {2, 3}) {
    const Poses truth = testing::RandomPoses(d, kPoses, rng, 2.0);
    const Matrix X = PosesToMatrix(truth);
    Matrix mirrored = X;
    mirrored.row(0) *= -1.0;
    const Poses rounded = RoundTopSubspace(mirrored, d, 0);
    ExpectValidRounding(rounded, d, 0);
    EXPECT_LE(MaxRelativePoseError(rounded, truth), kTolerance);
  }
}

TEST(RoundPoseWithAnchor, AgreesWithRoundWithAnchor) {
  std::mt19937 rng(600);
  SCOPED_TRACE(SeedLabel(600));
  for (int d : {2, 3}) {
    const Index n = 6;
    const Matrix X = RandomLiftedPoint(5, d, n, rng);
    const Poses all = RoundWithAnchor(X, d, 3);
    const Matrix Ya = X.middleCols(3 * (d + 1), d);
    const Vector pa = X.col(3 * (d + 1) + d);
    for (Index k = 0; k < n; ++k) {
      const Pose p = RoundPoseWithAnchor(Ya, pa, X.middleCols(k * (d + 1), d), X.col(k * (d + 1) + d));
      EXPECT_EQ((p.R - all[static_cast<std::size_t>(k)].R).norm(), 0.0) << "pose " << k;
      EXPECT_EQ((p.t - all[static_cast<std::size_t>(k)].t).norm(), 0.0) << "pose " << k;
    }
  }
}

TEST(RoundingName, UsesTheSummaryJsonNames) {
  EXPECT_EQ(RoundingName(RoundingMethod::kTopSubspace), "top-subspace");
  EXPECT_EQ(RoundingName(RoundingMethod::kAnchor), "anchor");
}

}  // namespace
}  // namespace asapp
