// Small pose graphs built directly in the tests (no file, no parser): random measurements on a
// chain plus random loop closures, and noise-free measurements of given poses.
#ifndef ASAPP_TESTS_PROBLEM_RANDOM_GRAPH_H_
#define ASAPP_TESTS_PROBLEM_RANDOM_GRAPH_H_

#include <numeric>
#include <random>
#include <utility>
#include <vector>

#include "asapp/graph/measurement.h"
#include "asapp/graph/pose_graph.h"
#include "geometry/geometry_test_util.h"

namespace asapp::testing {

/// Edge list (i, j) of a chain 0-1-...-(n-1) plus `loops` random extra edges between distinct poses
/// (either orientation, repeats allowed).
inline std::vector<std::pair<std::size_t, std::size_t>> RandomEdges(std::size_t n, std::size_t loops,
                                                                    std::mt19937& rng) {
  std::vector<std::pair<std::size_t, std::size_t>> edges;
  for (std::size_t k = 0; k + 1 < n; ++k) edges.emplace_back(k, k + 1);
  std::uniform_int_distribution<std::size_t> pick(0, n - 1);
  while (edges.size() + 1 < n + loops) {
    const std::size_t i = pick(rng), j = pick(rng);
    if (i != j) edges.emplace_back(i, j);
  }
  return edges;
}

/// A measurement of (i, j) with random rotation, Gaussian translation and weights in [0.5, 5].
inline RelativeMeasurement RandomMeasurement(int d, std::size_t i, std::size_t j, std::mt19937& rng) {
  std::uniform_real_distribution<double> weight(0.5, 5.0);
  RelativeMeasurement m;
  m.i = i;
  m.j = j;
  m.R = RandomRotation(d, rng);
  m.t = GaussianMatrix(d, 1, rng).col(0);
  m.kappa = weight(rng);
  m.tau = weight(rng);
  return m;
}

/// Random measurements on RandomEdges(n, loops): a connected graph with inconsistent cycles.
inline Measurements RandomMeasurements(int d, std::size_t n, std::size_t loops, std::mt19937& rng) {
  Measurements ms;
  for (const auto& [i, j] : RandomEdges(n, loops, rng)) ms.push_back(RandomMeasurement(d, i, j, rng));
  return ms;
}

/// Exact relative poses of `poses` on the given edges: R_ij = R_i^T R_j, t_ij = R_i^T (t_j - t_i).
inline Measurements NoiseFreeMeasurements(const Poses& poses,
                                          const std::vector<std::pair<std::size_t, std::size_t>>& edges,
                                          std::mt19937& rng) {
  std::uniform_real_distribution<double> weight(0.5, 5.0);
  Measurements ms;
  for (const auto& [i, j] : edges) {
    RelativeMeasurement m;
    m.i = i;
    m.j = j;
    m.R = poses[i].R.transpose() * poses[j].R;
    m.t = poses[i].R.transpose() * (poses[j].t - poses[i].t);
    m.kappa = weight(rng);
    m.tau = weight(rng);
    ms.push_back(m);
  }
  return ms;
}

/// A PoseGraph over ids 0..n-1 holding `ms`.
inline PoseGraph MakeGraph(int d, std::size_t n, Measurements ms) {
  std::vector<std::uint64_t> ids(n);
  std::iota(ids.begin(), ids.end(), std::uint64_t{0});
  return PoseGraph(d, std::move(ids), std::move(ms));
}

}  // namespace asapp::testing

#endif  // ASAPP_TESTS_PROBLEM_RANDOM_GRAPH_H_
