// Trajectory errors after the best rigid alignment (alignment.h): zero for a rigidly moved copy,
// hand-computed RMSEs for copies perturbed in a way whose best alignment is known in closed form.
#include "asapp/geometry/alignment.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "asapp/geometry/rotation.h"
#include "geometry/geometry_test_util.h"

namespace asapp {
namespace {

using testing::SeedLabel;

constexpr double kTolerance = 1e-9;
constexpr int kTrials = 50;
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

Poses Transformed(const Pose& G, const Poses& poses) {
  Poses out;
  for (const Pose& p : poses) out.push_back(G * p);
  return out;
}

TEST(ComputeTrajectoryErrors, IsZeroForARigidlyMovedCopy) {
  for (int d : {2, 3}) {
    for (int trial = 0; trial < kTrials; ++trial) {
      const unsigned seed = 10u + static_cast<unsigned>(trial);
      SCOPED_TRACE(SeedLabel(seed) + ", d = " + std::to_string(d));
      std::mt19937 rng(seed);
      const Poses reference = testing::RandomPoses(d, 20, rng, 10.0);
      const Pose G = testing::RandomPose(d, rng, 100.0);
      const Poses estimate = Transformed(G, reference);
      const TrajectoryErrors e = ComputeTrajectoryErrors(estimate, reference);
      EXPECT_LE(e.rotation_rmse_deg, 1e-6);  // an angle from acos-like formulas: ~sqrt(eps)
      EXPECT_LE(e.translation_rmse_m, kTolerance * 100.0);
      // The alignment is G^{-1}: it maps the estimate back onto the reference.
      const Pose Ginv = G.Inverse();
      EXPECT_LE((e.alignment.R - Ginv.R).norm(), kTolerance);
      EXPECT_LE((e.alignment.t - Ginv.t).norm(), kTolerance * 100.0);
    }
  }
}

// Positions that do not fix a rotation: all at one point, or (3D) on one line. The rotation part of
// the alignment then comes from the orientations, and a rigidly moved copy still has zero error.
TEST(ComputeTrajectoryErrors, IsZeroForMovedCopiesWithDegeneratePositions) {
  std::mt19937 rng(20);
  SCOPED_TRACE(SeedLabel(20));
  for (int d : {2, 3}) {
    Poses same_point = testing::RandomPoses(d, 6, rng);
    for (Pose& p : same_point) p.t = Vector::Ones(d);
    Poses on_line = testing::RandomPoses(d, 6, rng);
    for (std::size_t k = 0; k < on_line.size(); ++k)
      on_line[k].t = static_cast<double>(k) * Vector::Unit(d, 0);
    for (const Poses* reference : {&same_point, &on_line}) {
      const Pose G = testing::RandomPose(d, rng, 3.0);
      const TrajectoryErrors e = ComputeTrajectoryErrors(Transformed(G, *reference), *reference);
      EXPECT_LE(e.rotation_rmse_deg, 1e-6) << "d = " << d;
      EXPECT_LE(e.translation_rmse_m, kTolerance) << "d = " << d;
    }
  }
}

// One position moved by delta = eps (r_k - mu) away from the centroid mu. Then
// H = sum (r_i - mu)(e_i - mu_e)^T = C + eps u u^T is symmetric positive definite, so the best
// rotation is the identity, and the best translation is -delta/n. The aligned errors are
// delta (n-1)/n at pose k and -delta/n elsewhere, so
//   translation RMSE = sqrt(|delta|^2 ((n-1)^2 + (n-1)) / n^2 / n) = |delta| sqrt(n-1) / n.
TEST(ComputeTrajectoryErrors, MatchesHandComputedRmseForOneShiftedPosition) {
  for (int d : {2, 3}) {
    for (int trial = 0; trial < kTrials; ++trial) {
      const unsigned seed = 30u + static_cast<unsigned>(trial);
      SCOPED_TRACE(SeedLabel(seed) + ", d = " + std::to_string(d));
      std::mt19937 rng(seed);
      const std::size_t n = 10, k = 4;
      const Poses reference = testing::RandomPoses(d, n, rng, 5.0);
      Vector mu = Vector::Zero(d);
      for (const Pose& p : reference) mu += p.t / static_cast<double>(n);
      const Vector delta = 0.3 * (reference[k].t - mu);
      Poses estimate = reference;
      estimate[k].t += delta;
      const TrajectoryErrors e = ComputeTrajectoryErrors(estimate, reference);
      const double nd = static_cast<double>(n);
      EXPECT_NEAR(e.translation_rmse_m, delta.norm() * std::sqrt(nd - 1.0) / nd, kTolerance);
      EXPECT_LE(e.rotation_rmse_deg, 1e-6);
      EXPECT_LE((e.alignment.R - Matrix::Identity(d, d)).norm(), kTolerance);
      EXPECT_LE((e.alignment.t + delta / nd).norm(), kTolerance);
    }
  }
}

// Orientations changed but positions kept: the alignment stays the identity (it follows the
// positions) and the rotation RMSE is sqrt(sum theta_k^2 / n), in degrees.
TEST(ComputeTrajectoryErrors, MatchesHandComputedRmseForRotatedOrientations) {
  std::mt19937 rng(40);
  SCOPED_TRACE(SeedLabel(40));
  for (int d : {2, 3}) {
    const std::size_t n = 8;
    const Poses reference = testing::RandomPoses(d, n, rng, 5.0);
    Poses estimate = reference;
    const double theta1 = 0.2, theta2 = 0.5;
    Vector w = Vector::Zero(d == 2 ? 1 : 3);
    w(0) = theta1;
    estimate[1].R = reference[1].R * testing::RotationFromVector(w);
    w(0) = -theta2;
    estimate[6].R = testing::RotationFromVector(w) * reference[6].R;
    const TrajectoryErrors e = ComputeTrajectoryErrors(estimate, reference);
    const double expected = std::sqrt((theta1 * theta1 + theta2 * theta2) / static_cast<double>(n)) * kRadToDeg;
    EXPECT_NEAR(e.rotation_rmse_deg, expected, 1e-9) << "d = " << d;
    EXPECT_LE(e.translation_rmse_m, kTolerance) << "d = " << d;
  }
}

// A hand-written 2D case: three poses on the x axis, the middle one moved sideways by 0.3. The
// centroid moves by 0.1 in y; the positions are collinear in the reference, so H has rank one and
// its polar factor keeps the x axis: the errors are (0, -0.1), (0, 0.2), (0, -0.1) after alignment.
TEST(ComputeTrajectoryErrors, MatchesAHandWritten2DCase) {
  Poses reference, estimate;
  for (int k = 0; k < 3; ++k) {
    Vector t(2);
    t << static_cast<double>(k), 0.0;
    reference.push_back(Pose{Rotation2D(0.1 * k), t});
  }
  estimate = reference;
  estimate[1].t(1) += 0.3;
  const TrajectoryErrors e = ComputeTrajectoryErrors(estimate, reference);
  EXPECT_NEAR(e.translation_rmse_m, std::sqrt((0.01 + 0.04 + 0.01) / 3.0), kTolerance);
  EXPECT_NEAR(e.rotation_rmse_deg, 0.0, 1e-6);
}

TEST(AlignTrajectories, IsTheIdentityForEqualTrajectories) {
  std::mt19937 rng(50);
  SCOPED_TRACE(SeedLabel(50));
  for (int d : {2, 3}) {
    const Poses poses = testing::RandomPoses(d, 5, rng, 2.0);
    const Pose T = AlignTrajectories(poses, poses);
    EXPECT_LE((T.R - Matrix::Identity(d, d)).norm(), kTolerance);
    EXPECT_LE(T.t.norm(), kTolerance);
  }
}

}  // namespace
}  // namespace asapp
