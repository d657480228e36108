/// \file
/// Evaluation of SE(d) estimates: MLE cost (P1), its Riemannian gradient norm, and errors
/// against a reference (docs/INTERFACES.md "Scaling and metrics"; the keys of `asapp eval`).
#ifndef ASAPP_PROBLEM_EVALUATION_H_
#define ASAPP_PROBLEM_EVALUATION_H_

#include <optional>

#include "asapp/geometry/alignment.h"
#include "asapp/graph/pose_graph.h"

namespace asapp {

/// Metrics of one estimate of a graph.
struct EstimateEvaluation {
  double cost = 0.0;      ///< MLE cost, no 1/2.
  double gradnorm = 0.0;  ///< Frobenius norm of the Riemannian gradient on SE(d)^n.
  std::optional<TrajectoryErrors> errors;  ///< Against the reference, when one was given.
};

/// MLE cost of `poses` (one per vertex of `graph`).
double MleCost(const PoseGraph& graph, const Poses& poses);

/// Norm of the Riemannian gradient of the MLE cost on SE(d)^n at `poses`.
double MleGradientNorm(const PoseGraph& graph, const Poses& poses);

/// Cost, gradnorm and (with a reference) RMSEs of an estimate.
EstimateEvaluation EvaluateEstimate(const PoseGraph& graph, const Poses& poses, const Poses* reference = nullptr);

}  // namespace asapp

#endif  // ASAPP_PROBLEM_EVALUATION_H_
