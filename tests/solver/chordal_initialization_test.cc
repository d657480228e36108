// ChordalInitialization: exact on noise-free graphs (2D and 3D, in the frame of pose 0), one anchor
// per connected component, rotations in SO(d), and close to the optimum on a noisy graph.
#include "asapp/solver/chordal_initialization.h"

#include <gtest/gtest.h>

#include <random>

#include "asapp/geometry/rotation.h"
#include "solver/solver_test_graphs.h"

namespace asapp {
namespace {

constexpr double kExactTolerance = 1e-9;

Pose RandomPose(int d, std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Matrix M(d, d);
  for (Index i = 0; i < M.size(); ++i) M.data()[i] = normal(rng);
  Pose p{ProjectToSO(M), Vector(d)};
  for (int k = 0; k < d; ++k) p.t(k) = 3.0 * normal(rng);
  return p;
}

// Noise-free measurements of `truth` on a chain plus loop closures (i, i + 3).
Measurements ExactMeasurements(const Poses& truth, std::size_t offset = 0) {
  Measurements ms;
  for (std::size_t k = 0; k + 1 < truth.size(); ++k)
    for (std::size_t j : {k + 1, k + 3}) {
      if (j >= truth.size()) continue;
      RelativeMeasurement m;
      m.i = k + offset;
      m.j = j + offset;
      m.R = truth[k].R.transpose() * truth[j].R;
      m.t = truth[k].R.transpose() * (truth[j].t - truth[k].t);
      m.kappa = 1.0 + static_cast<double>(k % 3);
      m.tau = 2.0;
      ms.push_back(m);
    }
  return ms;
}

void ExpectSamePose(const Pose& a, const Pose& b, double tol) {
  EXPECT_LE((a.R - b.R).norm(), tol);
  EXPECT_LE((a.t - b.t).norm(), tol * std::max(1.0, b.t.norm()));
}

TEST(ChordalInitialization, RecoversNoiseFreePosesInTheFrameOfPoseZero) {
  for (int d : {2, 3}) {
    std::mt19937 rng(30 + d);
    SCOPED_TRACE("d " + std::to_string(d) + ", seed " + std::to_string(30 + d));
    Poses truth(15);
    for (Pose& p : truth) p = RandomPose(d, rng);
    const std::optional<Poses> init = ChordalInitialization(d, truth.size(), ExactMeasurements(truth));
    ASSERT_TRUE(init.has_value());
    const Pose to_zero = truth[0].Inverse();
    for (std::size_t k = 0; k < truth.size(); ++k) ExpectSamePose((*init)[k], to_zero * truth[k], kExactTolerance);
  }
}

TEST(ChordalInitialization, AnchorsEveryComponentAndLeavesIsolatedPosesAtIdentity) {
  std::mt19937 rng(40);
  Poses a(5), b(4);
  for (Pose& p : a) p = RandomPose(2, rng);
  for (Pose& p : b) p = RandomPose(2, rng);
  Measurements ms = ExactMeasurements(a);
  const Measurements second = ExactMeasurements(b, 6);  // poses 6..9; pose 5 is isolated
  ms.insert(ms.end(), second.begin(), second.end());
  const std::optional<Poses> init = ChordalInitialization(2, 10, ms);
  ASSERT_TRUE(init.has_value());
  for (std::size_t k = 0; k < a.size(); ++k) ExpectSamePose((*init)[k], a[0].Inverse() * a[k], kExactTolerance);
  ExpectSamePose((*init)[5], Pose::Identity(2), 0.0);
  for (std::size_t k = 0; k < b.size(); ++k) ExpectSamePose((*init)[6 + k], b[0].Inverse() * b[k], kExactTolerance);
}

TEST(ChordalInitialization, NoisyRotationsAreRotations) {
  Poses truth;
  const PoseGraph graph = testing::NoisySurvey2D(40, 8, 41, &truth);
  const std::optional<std::vector<Matrix>> rotations = ChordalRotations(2, 40, graph.measurements());
  ASSERT_TRUE(rotations.has_value());
  for (const Matrix& R : *rotations) {
    EXPECT_LE((R.transpose() * R - Matrix::Identity(2, 2)).norm(), 1e-12);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  }
  // Small noise: every rotation within a few degrees of the truth (expressed in pose 0's frame).
  for (std::size_t k = 0; k < truth.size(); ++k)
    EXPECT_LT(GeodesicAngle((*rotations)[k], truth[0].R.transpose() * truth[k].R), 0.2) << "pose " << k;
}

}  // namespace
}  // namespace asapp
