#include "certify_robust.h"

#include <algorithm>
#include <iomanip>
#include <sstream>

#include "cli_common.h"

namespace asapp::cli {

std::string OutliersCsv(const PoseGraph& graph, const GncResult& result) {
  std::ostringstream os;
  os << "i,j,weight,residual_sq,inlier\n" << std::setprecision(12);
  const Measurements& ms = graph.measurements();
  for (std::size_t e = 0; e < ms.size(); ++e) {
    const double r2 = e < result.residuals_sq.size() ? result.residuals_sq[e] : 0.0;
    os << graph.id(ms[e].i) << ',' << graph.id(ms[e].j) << ',' << result.weights[e] << ',' << r2 << ','
       << (result.inliers[e] ? 1 : 0) << '\n';
  }
  return os.str();
}

void AddRobustKeys(const PoseGraph& graph, const GncResult& result, double parse_s, nlohmann::json* summary) {
  nlohmann::json& j = *summary;
  j["robust"] = "gnc-tls";
  j["certified_means"] = "the weighted problem at the final weights is certified";
  j["edges_rejected"] = result.edges_rejected;
  j["gnc_stages"] = result.stages;
  j["gnc_threshold_sq"] = JsonNumber(result.threshold_sq);
  j["gnc_threshold_default_sq"] = JsonNumber(result.threshold_sq_default);
  j["gnc_calibrated_threshold_sq"] = JsonNumber(result.calibrated_threshold_sq);
  j["gnc_calibrated"] = result.calibrated;
  j["gnc_calibration_advised"] = result.calibration_advised;
  j["gnc_termination"] = GncTerminationName(result.termination);
  j["gnc_mu_initial"] = JsonNumber(result.mu_initial);
  j["gnc_mu_final"] = JsonNumber(result.mu_final);
  j["gnc_bridges"] = result.bridges;
  j["tls_cost"] = JsonNumber(result.tls_cost);
  double max_inlier_ratio = 0.0;
  for (std::size_t e = 0; e < result.residuals_sq.size(); ++e)
    if (result.inliers[e] && !result.trusted[e])
      max_inlier_ratio = std::max(max_inlier_ratio, result.residuals_sq[e] / result.threshold_sq);
  j["gnc_max_inlier_ratio"] = JsonNumber(max_inlier_ratio);
  std::size_t trusted = 0;
  for (bool t : result.trusted) trusted += t ? 1 : 0;
  j["gnc_trusted_edges"] = trusted;
  j["edges"] = graph.num_measurements();
  j["weighted_edges"] = result.final_solve.num_measurements;
  j["seconds"] = JsonNumber(result.seconds + parse_s);
  nlohmann::json stages;
  stages["parse"] = JsonNumber(parse_s);
  for (const auto& [name, seconds] : result.solve_stages) stages[name] = JsonNumber(seconds);
  stages["gnc"] = JsonNumber(result.seconds - result.solve_seconds);
  j["stages"] = stages;
  nlohmann::json history = nlohmann::json::array();
  for (const GncStage& s : result.history) {
    nlohmann::json h;
    h["stage"] = s.stage;
    h["pass"] = s.pass;
    h["mu"] = JsonNumber(s.mu);
    h["max_rank"] = s.max_rank;
    h["termination"] = CertifyTerminationName(s.termination);
    h["weight_sum"] = JsonNumber(s.weight_sum);
    h["rejected"] = s.rejected;
    h["bridges"] = s.bridges;
    h["certified"] = s.certified;
    h["f_star"] = JsonNumber(s.f_star);
    h["max_ratio"] = JsonNumber(s.max_ratio);
    h["seconds"] = JsonNumber(s.seconds);
    history.push_back(h);
  }
  j["gnc_history"] = history;
  if (!result.message.empty()) j["message"] = result.message;
}

std::string GncReport(const GncResult& result) {
  std::ostringstream os;
  os << "gnc-tls: " << GncTerminationName(result.termination) << " after " << result.stages
     << " certified solves, threshold cbar^2 = " << std::setprecision(6) << result.threshold_sq << ", "
     << result.edges_rejected << " of " << result.weights.size() << " edges rejected";
  if (result.bridges > 0) os << ", " << result.bridges << " kept for connectivity";
  if (result.calibrated)
    os << "\ngnc-tls: threshold calibrated to the accepted residuals (default " << std::setprecision(6)
       << result.threshold_sq_default << "; docs/DESIGN.md \"Outlier rejection (GNC-TLS)\")";
  os << "\n" << std::setprecision(10) << "gnc-tls: TLS cost " << result.tls_cost << ", " << std::setprecision(3)
     << result.seconds << " s; certified refers to the weighted problem at the final weights\n";
  return os.str();
}

}  // namespace asapp::cli
