#include "solve_robust.h"

#include <iomanip>
#include <sstream>

#include "cli_common.h"

namespace asapp::cli {

std::string SolveOutliersCsv(const PoseGraph& graph, const RobustReport& robust) {
  std::ostringstream os;
  os << "i,j,owner,weight,residual_sq,inlier\n" << std::setprecision(12);
  const Measurements& ms = graph.measurements();
  for (std::size_t e = 0; e < ms.size() && e < robust.weights.size(); ++e) {
    const double r2 = e < robust.residuals_sq.size() ? robust.residuals_sq[e] : 0.0;
    os << graph.id(ms[e].i) << ',' << graph.id(ms[e].j) << ',' << robust.owners[e] << ',' << robust.weights[e] << ','
       << r2 << ',' << (robust.inliers[e] ? 1 : 0) << '\n';
  }
  return os.str();
}

void AddSolveRobustKeys(const RobustReport& robust, nlohmann::json* summary) {
  nlohmann::json& j = *summary;
  j["robust"] = robust.method;
  if (robust.method == "none") return;
  j["cost_means"] = "cost, lifted_cost and gradnorm are those of the weighted problem at the final weights";
  j["edges_rejected"] = robust.edges_rejected;
  j["gnc_kept_components"] = robust.kept_components;
  j["gnc_stages"] = robust.stages;
  j["gnc_stages_in"] = robust.stages_in;
  j["gnc_calibrated"] = robust.calibrated;
  j["gnc_calibration_advised"] = robust.calibration_advised;
  j["gnc_calibrated_threshold_sq"] = JsonNumber(robust.calibrated_threshold_sq);
  j["gnc_threshold_sq"] = JsonNumber(robust.threshold_sq);
  j["gnc_settled"] = robust.settled;
  j["gnc_shared_weight_mismatches"] = robust.shared_weight_mismatches;
  j["gnc_refactorizations"] = robust.refactorizations;
  j["gnc_refactorize_seconds"] = JsonNumber(robust.refactorize_seconds);
}

}  // namespace asapp::cli
