#include "asapp/problem/evaluation.h"

#include "asapp/common/check.h"
#include "asapp/geometry/lifted.h"
#include "asapp/problem/lifted_problem.h"

namespace asapp {

double MleCost(const PoseGraph& graph, const Poses& poses) {
  ASAPP_CHECK(poses.size() == graph.num_poses()) << "estimate size does not match graph";
  return LiftedProblem(graph).Cost(PosesToMatrix(poses));
}

double MleGradientNorm(const PoseGraph& graph, const Poses& poses) {
  ASAPP_CHECK(poses.size() == graph.num_poses()) << "estimate size does not match graph";
  return LiftedProblem(graph).RiemannianGradient(PosesToMatrix(poses)).norm();
}

EstimateEvaluation EvaluateEstimate(const PoseGraph& graph, const Poses& poses, const Poses* reference) {
  ASAPP_CHECK(poses.size() == graph.num_poses()) << "estimate size does not match graph";
  const LiftedProblem problem(graph);
  const Matrix T = PosesToMatrix(poses);
  EstimateEvaluation e;
  e.cost = problem.Cost(T);
  e.gradnorm = problem.RiemannianGradient(T).norm();
  if (reference != nullptr) e.errors = ComputeTrajectoryErrors(poses, *reference);
  return e;
}

}  // namespace asapp
