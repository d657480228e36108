// Pose graphs made by the solver tests themselves (seeded): a noisy 2D lawn-mower survey with loop
// closures (certifiable, like a real SLAM graph), and the "hard" ring whose twisted start is a
// spurious local minimum at rank d = 2.
#ifndef ASAPP_TESTS_SOLVER_SOLVER_TEST_GRAPHS_H_
#define ASAPP_TESTS_SOLVER_SOLVER_TEST_GRAPHS_H_

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <random>
#include <utility>
#include <vector>

#include "asapp/geometry/rotation.h"
#include "asapp/graph/pose_graph.h"
#include "asapp/solver/chordal_initialization.h"

namespace asapp::testing {

/// The graph without the edges in `drop` (indices into its measurements).
inline PoseGraph WithoutEdges(const PoseGraph& g, const std::vector<std::size_t>& drop) {
  Measurements ms;
  for (std::size_t e = 0; e < g.num_measurements(); ++e)
    if (std::find(drop.begin(), drop.end(), e) == drop.end()) ms.push_back(g.measurements()[e]);
  return PoseGraph(g.dim(), g.ids(), ms);
}

/// A PoseGraph over ids 0..n-1 holding `ms`.
inline PoseGraph GraphOf(int d, std::size_t n, Measurements ms) {
  std::vector<std::uint64_t> ids(n);
  std::iota(ids.begin(), ids.end(), std::uint64_t{0});
  return PoseGraph(d, std::move(ids), std::move(ms));
}

/// The measurement of pose j seen from pose i, perturbed by a rotation of angle ~ N(0, sigma_r)
/// about a random axis and translation noise ~ N(0, sigma_t^2 I).
inline RelativeMeasurement NoisyMeasurement(const Pose& a, const Pose& b, std::size_t i, std::size_t j,
                                            double sigma_r, double sigma_t, double kappa, double tau,
                                            std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  const int d = a.dim();
  RelativeMeasurement m;
  m.i = i;
  m.j = j;
  Matrix noise;
  if (d == 2) {
    noise = Rotation2D(sigma_r * normal(rng));
  } else {
    Eigen::Vector3d axis(normal(rng), normal(rng), normal(rng));
    noise = Eigen::AngleAxisd(sigma_r * normal(rng), axis.normalized()).toRotationMatrix();
  }
  m.R = a.R.transpose() * b.R * noise;
  m.t = a.R.transpose() * (b.t - a.t);
  for (int k = 0; k < d; ++k) m.t(k) += sigma_t * normal(rng);
  m.kappa = kappa;
  m.tau = tau;
  return m;
}

/// A 2D lawn-mower survey of n poses on a unit grid (rows of `row_length` poses): odometry between
/// consecutive poses, and loop closures between poses of neighbouring rows that lie 1 m apart.
/// Rotation noise 0.05 rad, translation noise 0.05 m, kappa 100, tau 20.
inline PoseGraph NoisySurvey2D(std::size_t n, std::size_t row_length, unsigned seed, Poses* truth_out = nullptr) {
  std::mt19937 rng(seed);
  Poses truth(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t row = k / row_length, col = k % row_length;
    const bool forward = row % 2 == 0;
    const double x = forward ? static_cast<double>(col) : static_cast<double>(row_length - 1 - col);
    truth[k] = Pose{Rotation2D(forward ? 0.0 : M_PI), Vector(2)};
    truth[k].t << x, static_cast<double>(row);
  }
  Measurements ms;
  for (std::size_t k = 0; k + 1 < n; ++k)
    ms.push_back(NoisyMeasurement(truth[k], truth[k + 1], k, k + 1, 0.05, 0.05, 100.0, 20.0, rng));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 2; j < n; ++j)
      if ((truth[i].t - truth[j].t).norm() < 1.01 && j / row_length == i / row_length + 1)
        ms.push_back(NoisyMeasurement(truth[i], truth[j], i, j, 0.05, 0.05, 100.0, 20.0, rng));
  if (truth_out != nullptr) *truth_out = truth;
  return GraphOf(2, n, std::move(ms));
}

/// NoisySurvey2D with the information its noise really has (0.05 rad, 0.05 m: kappa = tau = 400
/// instead of 100 and 20), for outlier tests: with the conservative weights a planted edge that
/// happens to be only moderately wrong fits within the TLS threshold and is, for TLS, an inlier
/// (keeping it costs less than rejecting it); calibrated weights make every planted edge an outlier
/// by a wide margin.
inline PoseGraph CalibratedSurvey2D(std::size_t n, std::size_t row_length, unsigned seed) {
  const PoseGraph g = NoisySurvey2D(n, row_length, seed);
  Measurements ms = g.measurements();
  for (RelativeMeasurement& m : ms) {
    m.kappa = 1.0 / (0.05 * 0.05);
    m.tau = 1.0 / (0.05 * 0.05);
  }
  return PoseGraph(2, g.ids(), std::move(ms));
}

/// `graph` with every measurement's kappa and tau times `factor` (< 1: information more cautious
/// than the noise, as on graphs whose residuals sit far below their model).
inline PoseGraph WithInformationScaled(const PoseGraph& graph, double factor) {
  Measurements ms = graph.measurements();
  for (RelativeMeasurement& m : ms) {
    m.kappa *= factor;
    m.tau *= factor;
  }
  return PoseGraph(graph.dim(), graph.ids(), std::move(ms));
}

/// A ring of n 2D poses on a circle of radius 5 with one noisy measurement per consecutive pair
/// (kappa 10, tau 0.1: rotations dominate), and its "twisted" start: every rotation turned by
/// 2 pi k / n, so the rotation errors wind once around the ring. At rank 2 that is a spurious local
/// minimum (each edge off by 2 pi / n); lifted to rank 3 it can unwind.
struct TwistedRing {
  PoseGraph graph;      ///< The measurements.
  Poses twisted_start;  ///< Rotations twisted, translations least squares for them.
};

/// Builds the ring and its twisted start (translations: least squares for the twisted rotations).
inline TwistedRing MakeTwistedRing(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  Poses truth(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double a = 2.0 * M_PI * static_cast<double>(k) / static_cast<double>(n);
    truth[k] = Pose{Rotation2D(a + M_PI / 2.0), Vector(2)};
    truth[k].t << 5.0 * std::cos(a), 5.0 * std::sin(a);
  }
  Measurements ms;
  for (std::size_t k = 0; k < n; ++k)
    ms.push_back(NoisyMeasurement(truth[k], truth[(k + 1) % n], k, (k + 1) % n, 0.05, 0.05, 10.0, 0.1, rng));
  std::vector<Matrix> rotations(n);
  for (std::size_t k = 0; k < n; ++k)
    rotations[k] = truth[k].R * Rotation2D(2.0 * M_PI * static_cast<double>(k) / static_cast<double>(n));
  TwistedRing ring{GraphOf(2, n, ms), {}};
  ring.twisted_start = *TranslationsForRotations(2, n, ms, rotations);
  return ring;
}

}  // namespace asapp::testing

#endif  // ASAPP_TESTS_SOLVER_SOLVER_TEST_GRAPHS_H_
