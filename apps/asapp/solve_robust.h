// The outputs of `asapp solve --robust gnc-tls` (docs/INTERFACES.md): outliers.csv and the robust
// keys of summary.json.
#ifndef ASAPP_APPS_SOLVE_ROBUST_H_
#define ASAPP_APPS_SOLVE_ROBUST_H_

#include <nlohmann/json.hpp>
#include <string>

#include "asapp/engine/solve_result.h"
#include "asapp/graph/pose_graph.h"

namespace asapp::cli {

/// outliers.csv of a robust solve: header `i,j,owner,weight,residual_sq,inlier`, one row per input
/// edge in input order, i and j as vertex ids, owner the robot that set the weight.
std::string SolveOutliersCsv(const PoseGraph& graph, const RobustReport& robust);

/// Adds robust ("none" or "gnc-tls") and, for gnc-tls, edges_rejected, gnc_stages, gnc_threshold_sq,
/// gnc_settled, gnc_refactorizations, gnc_refactorize_seconds, cost_means.
void AddSolveRobustKeys(const RobustReport& robust, nlohmann::json* summary);

}  // namespace asapp::cli

#endif  // ASAPP_APPS_SOLVE_ROBUST_H_
