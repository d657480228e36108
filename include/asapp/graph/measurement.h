/// \file
/// RelativeMeasurement: one edge (i, j) of a pose graph, the noisy relative pose of j in i's frame.
///
/// Cost of the edge (docs/DESIGN.md "The cost", (P1), no factor 1/2):
///   kappa ||R_j - R_i R_ij||_F^2 + tau ||t_j - t_i - R_i t_ij||^2.
/// Class invariant: i != j, R is a rotation (d x d), t has d rows, kappa > 0, tau > 0.
#ifndef ASAPP_GRAPH_MEASUREMENT_H_
#define ASAPP_GRAPH_MEASUREMENT_H_

#include <cstddef>
#include <vector>

#include "asapp/common/types.h"

namespace asapp {

/// One relative pose measurement between poses i and j (0-based graph indices).
struct RelativeMeasurement {
  std::size_t i = 0;   ///< Index of the first pose (the measurement is in its frame).
  std::size_t j = 0;   ///< Index of the second pose.
  Matrix R;            ///< Measured relative rotation R_ij (d x d).
  Vector t;            ///< Measured relative translation t_ij (d x 1).
  double kappa = 1.0;  ///< Rotation weight.
  double tau = 1.0;    ///< Translation weight.
  std::size_t line = 0;  ///< Line of the input file it came from (0 if none).

  int dim() const { return static_cast<int>(t.size()); }
};

using Measurements = std::vector<RelativeMeasurement>;  ///< Edge list of a graph.

}  // namespace asapp

#endif  // ASAPP_GRAPH_MEASUREMENT_H_
