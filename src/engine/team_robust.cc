// The end of a robust in-process run: each edge's weight from its owner, and the final metrics
// of the weighted problem (see engine/team.h, agent/robust_weights.h).
#include <algorithm>
#include <utility>

#include "asapp/common/check.h"
#include "asapp/graph/odometry.h"
#include "asapp/graph/pair_edges.h"
#include "asapp/solver/tls_weights.h"
#include "engine/agent_setup.h"
#include "engine/team.h"

namespace asapp {

std::size_t RobustCandidates(const PoseGraph& graph, bool robust_odometry) {
  if (robust_odometry) return graph.num_measurements();
  std::size_t n = 0;
  for (bool odometry : OdometryMask(graph)) n += odometry ? 0 : 1;
  return n;
}

void FinishRobustResult(const PoseGraph& graph, const Partition& partition, const std::vector<double>& weights,
                        double weight_floor, const Matrix& X, SolveResult* result) {
  RobustReport& r = result->robust;
  const Measurements& ms = graph.measurements();
  r.weights = weights;
  r.owners.clear();
  r.inliers.clear();
  r.edges_rejected = 0;
  Measurements weighted = ms;
  for (std::size_t e = 0; e < ms.size(); ++e) {
    r.owners.push_back(std::min(partition.robot_of_pose[ms[e].i], partition.robot_of_pose[ms[e].j]));
    r.inliers.push_back(weights[e] >= 0.5);
    r.edges_rejected += weights[e] >= 0.5 ? 0 : 1;
    const double floored = std::max(weights[e], weight_floor);
    weighted[e].kappa *= floored;
    weighted[e].tau *= floored;
  }
  Measurements kept;
  for (std::size_t e = 0; e < ms.size(); ++e)
    if (r.inliers[e]) kept.push_back(ms[e]);
  r.kept_components = PoseGraph(graph.dim(), graph.ids(), kept).NumConnectedComponents();
  const PoseGraph weighted_graph(graph.dim(), graph.ids(), weighted);
  FinishResult(weighted_graph, partition, LiftedProblem(weighted_graph), X, result);
  r.residuals_sq = EdgeResidualsSq(ms, result->poses);
}

void Team::FinishRobust(const Matrix& X, SolveResult* result) const {
  RobustReport& r = result->robust;
  r = RobustReport{};
  r.method = "gnc-tls";
  const Measurements& ms = graph_.measurements();
  // Robot a's view lists its private, then its shared edges, each in graph order; the n-th edge
  // of the graph between (i, j) that robot a sees is the n-th such edge of its view.
  std::vector<PairEdges> slots(agents_.size());
  for (std::size_t a = 0; a < agents_.size(); ++a) {
    const RobotView& v = views_[a];
    std::size_t e = 0;
    for (const Measurements* list : {&v.private_edges, &v.shared_edges})
      for (const RelativeMeasurement& m : *list) slots[a].Add(m.i, m.j, e++);
  }
  std::vector<PairEdges::Cursor> used(slots.begin(), slots.end());
  r.settled = true;
  for (const auto& agent : agents_) {
    r.stages = std::max(r.stages, agent->robust().stage());
    r.settled = r.settled && agent->robust().settled();
    r.refactorizations += agent->telemetry().robust_refactorizations;
    r.refactorize_seconds += agent->telemetry().robust_refactorize_seconds;
  }
  r.threshold_sq = agents_.front()->robust().threshold_sq();
  std::vector<double> weights;
  for (std::size_t e = 0; e < ms.size(); ++e) {
    const auto k = static_cast<std::size_t>(std::min(partition_.robot_of_pose[ms[e].i], partition_.robot_of_pose[ms[e].j]));
    const std::optional<std::size_t> slot = used[k].Next(ms[e].i, ms[e].j);
    ASAPP_CHECK(slot) << "edge " << e << " is not in its owner's view";
    weights.push_back(agents_[k]->robust().weights()[*slot]);
  }
  // The owner rule's invariant: the other end of every shared edge uses the owner's weight.
  for (std::size_t a = 0; a < agents_.size(); ++a) {
    const RobotView& v = views_[a];
    const RobustWeights& w = agents_[a]->robust();
    std::vector<PairEdges::Cursor> at_owner(slots.begin(), slots.end());  // the n-th (i, j) edge here is the n-th there
    for (std::size_t k = 0; k < v.shared_edges.size(); ++k) {
      const std::size_t local = v.private_edges.size() + k;
      const RelativeMeasurement& m = v.shared_edges[k];
      const auto owner = static_cast<std::size_t>(w.owners()[local]);
      const std::optional<std::size_t> there = at_owner[owner].Next(m.i, m.j);
      if (owner == a) continue;
      ASAPP_CHECK(there) << "shared edge " << m.i << "-" << m.j << " is not in its owner's view";
      if (agents_[owner]->robust().weights()[*there] != w.weights()[local]) ++r.shared_weight_mismatches;
    }
  }
  FinishRobustResult(graph_, partition_, weights, options_.robust.weight_floor, X, result);
}

}  // namespace asapp
