#include "asapp/solver/gnc.h"

#include <algorithm>
#include <utility>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <ostream>

#include "asapp/common/check.h"
#include "asapp/graph/odometry.h"
#include "common/union_find.h"

namespace asapp {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// max over the robust (not trusted) edges of r2; 0 when there are none.
double MaxRobustResidual(const std::vector<double>& r2, const std::vector<bool>& trusted) {
  double m = 0.0;
  for (std::size_t e = 0; e < r2.size(); ++e)
    if (!trusted[e]) m = std::max(m, r2[e]);
  return m;
}

}  // namespace

bool GncOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!(threshold_sq >= 0.0) || !std::isfinite(threshold_sq))
    return fail("threshold_sq must be finite and >= 0 (0: the chi-square rule), got " + std::to_string(threshold_sq));
  if (!(confidence > 0.0 && confidence < 1.0))
    return fail("confidence must lie in (0, 1), got " + std::to_string(confidence));
  if (!(mu_factor > 1.0) || !std::isfinite(mu_factor))
    return fail("mu_factor must be finite and > 1, got " + std::to_string(mu_factor));
  if (max_stages < 1) return fail("max_stages must be >= 1, got " + std::to_string(max_stages));
  if (!(calibration_factor > 0.0) || !std::isfinite(calibration_factor))
    return fail("calibration_factor must be finite and > 0, got " + std::to_string(calibration_factor));
  if (!(calibration_floor >= 0.0 && calibration_floor < 0.5))
    return fail("calibration_floor must lie in [0, 0.5), got " + std::to_string(calibration_floor));
  if (!(calibration_quantile > 0.0 && calibration_quantile <= 1.0))
    return fail("calibration_quantile must lie in (0, 1], got " + std::to_string(calibration_quantile));
  if (!(weight_tolerance > 0.0 && weight_tolerance < 0.5))
    return fail("weight_tolerance must lie in (0, 0.5), got " + std::to_string(weight_tolerance));
  return true;
}

double GncOptions::ThresholdSq(int d, std::size_t robust_edges) const {
  return threshold_sq > 0.0 ? threshold_sq : DefaultTlsThresholdSq(d, confidence, robust_edges);
}

std::ostream& operator<<(std::ostream& os, const GncOptions& o) {
  return os << "threshold_sq = " << o.threshold_sq << (o.threshold_sq > 0.0 ? "" : " (chi-square rule)") << "\n"
            << "confidence = " << o.confidence << "\n"
            << "mu_factor = " << o.mu_factor << "\n"
            << "max_stages = " << o.max_stages << "\n"
            << "weight_tolerance = " << o.weight_tolerance << "\n"
            << "robust_odometry = " << (o.robust_odometry ? "true" : "false") << "\n"
            << "cap_intermediate_rank = " << (o.cap_intermediate_rank ? "true" : "false") << "\n"
            << "calibrate_threshold = " << (o.calibrate_threshold ? "true" : "false") << "\n"
            << "calibration_factor = " << o.calibration_factor << "\n"
            << "calibration_quantile = " << o.calibration_quantile << "\n"
            << "calibration_min_edges = " << o.calibration_min_edges << "\n"
            << "calibration_floor = " << o.calibration_floor << "\n";
}

std::string GncTerminationName(GncTermination termination) {
  switch (termination) {
    case GncTermination::kConverged:
      return "converged";
    case GncTermination::kMaxStages:
      return "max_stages";
    case GncTermination::kTimeLimit:
      return "time_limit";
    case GncTermination::kUserStopped:
      return "user_stopped";
    case GncTermination::kSolverFailed:
      return "solver_failed";
  }
  return "unknown";
}

Measurements WeightedMeasurements(std::size_t n, const Measurements& ms, const std::vector<double>& weights,
                                  double drop_below, std::vector<std::size_t>* bridges) {
  ASAPP_CHECK(weights.size() == ms.size()) << weights.size() << " weights for " << ms.size() << " edges";
  internal::UnionFind components(n);
  std::vector<char> keep(ms.size(), 0);
  for (std::size_t e = 0; e < ms.size(); ++e) {
    ASAPP_CHECK(weights[e] >= 0.0 && weights[e] <= 1.0) << "weight " << weights[e] << " of edge " << e;
    if (weights[e] >= drop_below) {
      keep[e] = 1;
      components.Join(ms[e].i, ms[e].j);
    }
  }
  if (bridges != nullptr) bridges->clear();
  // Dropped edges that join two components stay, at full information (gnc.h file comment).
  for (std::size_t e = 0; e < ms.size(); ++e) {
    if (keep[e] == 0 && components.Join(ms[e].i, ms[e].j)) {
      keep[e] = 2;
      if (bridges != nullptr) bridges->push_back(e);
    }
  }
  Measurements out;
  out.reserve(ms.size());
  for (std::size_t e = 0; e < ms.size(); ++e) {
    if (keep[e] == 0) continue;
    out.push_back(ms[e]);
    if (keep[e] == 1) {
      out.back().kappa *= weights[e];
      out.back().tau *= weights[e];
    }
  }
  return out;
}

namespace {

// One GNC run at threshold cbar2 (gnc.h, steps 1-3), within certify.time_limit_s.
GncResult RunGnc(const PoseGraph& graph, const GncOptions& gnc, const CertifyOptions& certify, const Poses* initial,
                 const std::vector<bool>& trusted, double cbar2, int pass) {
  const Clock::time_point start = Clock::now();
  const int d = graph.dim();
  const std::size_t n = graph.num_poses();
  const Measurements& ms = graph.measurements();

  GncResult result;
  result.trusted = trusted;
  result.threshold_sq = cbar2;
  std::vector<double> weights(ms.size(), 1.0);
  Poses current;
  const Poses* warm = initial;
  double mu = 0.0;
  double max_r2 = 0.0;

  // One certified solve of the current weights at rank cap `max_rank`: updates current, the
  // residuals, the history and the final-solve fields. False, with the termination set, when the
  // time is up or the solver could not start.
  auto solve = [&](int stage, int max_rank) {
    CertifyOptions options = certify;
    options.max_rank = max_rank;
    options.time_limit_s = certify.time_limit_s - Since(start);
    if (!(options.time_limit_s > 0.0)) {
      // Out of time: stop, except that the first solve always runs (it stops at once after its
      // initialisation), so that there is an estimate to return.
      if (!current.empty()) {
        result.termination = GncTermination::kTimeLimit;
        return false;
      }
      options.time_limit_s = std::numeric_limits<double>::min();
    }
    std::vector<std::size_t> bridges;
    const Measurements weighted = WeightedMeasurements(n, ms, weights, gnc.weight_tolerance, &bridges);
    for (std::size_t e : bridges) weights[e] = 1.0;  // what the problem uses (gnc.h file comment)
    CertifySummary summary = SolveCertified(d, n, weighted, options, warm);
    ++result.stages;
    result.solve_seconds += summary.seconds;
    for (const auto& [name, seconds] : summary.stages) result.solve_stages[name] += seconds;
    if (summary.termination == CertifyTerminationReason::kInitializationFailed) {
      result.termination = GncTermination::kSolverFailed;
      result.message = "stage " + std::to_string(stage) + ": " + summary.message;
      if (current.empty()) result.final_solve = std::move(summary);
      return false;
    }
    current = summary.poses;
    warm = &current;
    result.residuals_sq = EdgeResidualsSq(ms, current);
    max_r2 = MaxRobustResidual(result.residuals_sq, result.trusted);
    GncStage record;
    record.stage = stage;
    record.pass = pass;
    record.mu = mu;
    record.max_rank = max_rank;
    record.weight_sum = std::accumulate(weights.begin(), weights.end(), 0.0);
    record.rejected = static_cast<std::size_t>(std::count_if(weights.begin(), weights.end(), [](double w) { return w < 0.5; }));
    record.bridges = bridges.size();
    record.termination = summary.termination;
    record.certified = summary.certified;
    record.f_star = summary.f_star;
    record.max_ratio = max_r2 / cbar2;
    record.seconds = summary.seconds;
    result.history.push_back(record);
    if (gnc.stage_callback) gnc.stage_callback(record);
    result.weights = weights;
    result.bridges = bridges.size();
    result.mu_final = mu;
    result.final_solve = std::move(summary);
    return true;
  };
  // With cap_intermediate_rank every solve stops at the initial rank (gnc.h file comment), and a
  // final one that did not certify there climbs the full staircase from where it stopped.
  const int stage_rank = gnc.cap_intermediate_rank ? certify.initial_rank : certify.max_rank;
  auto capped_uncertified = [&]() {
    return stage_rank < certify.max_rank && result.final_solve.termination == CertifyTerminationReason::kMaxRankReached;
  };
  auto stopped = [&]() {
    const CertifyTerminationReason why = result.final_solve.termination;
    if (why == CertifyTerminationReason::kUserStopped) result.termination = GncTermination::kUserStopped;
    if (why == CertifyTerminationReason::kTimeLimit) result.termination = GncTermination::kTimeLimit;
    return why == CertifyTerminationReason::kUserStopped || why == CertifyTerminationReason::kTimeLimit;
  };

  for (int stage = 0;; ++stage) {
    if (!solve(stage, stage_rank)) break;
    if (stopped()) break;
    // Final: stage 0 with every robust residual inside the quadratic part of TLS (all inliers), or
    // a solve whose weights were binary.
    auto is_final = [&]() { return stage == 0 ? max_r2 <= cbar2 : WeightsAreBinary(weights, gnc.weight_tolerance); };
    if (is_final() && capped_uncertified()) {
      if (!solve(stage, certify.max_rank) || stopped()) break;
    }
    if (is_final()) {
      result.termination = GncTermination::kConverged;
      break;
    }
    if (stage == 0) {
      mu = InitialMu(max_r2, cbar2);
      result.mu_initial = mu;
    } else {
      mu *= gnc.mu_factor;
    }
    if (stage >= gnc.max_stages) {
      result.termination = GncTermination::kMaxStages;
      break;
    }
    for (std::size_t e = 0; e < ms.size(); ++e)
      weights[e] = result.trusted[e] ? 1.0 : TlsWeight(result.residuals_sq[e], cbar2, mu);
  }

  result.converged = result.termination == GncTermination::kConverged;
  result.poses = current;
  if (result.weights.empty()) result.weights = weights;
  result.inliers.assign(ms.size(), true);
  result.tls_cost = 0.0;
  for (std::size_t e = 0; e < ms.size(); ++e) {
    result.inliers[e] = result.trusted[e] || result.weights[e] >= 0.5;
    if (!result.inliers[e]) ++result.edges_rejected;
    if (!result.residuals_sq.empty())
      result.tls_cost += result.trusted[e] ? result.residuals_sq[e] : TlsCost(result.residuals_sq[e], cbar2);
  }
  result.seconds = Since(start);
  return result;
}

}  // namespace

double CalibratedThresholdSq(const GncResult& result, double factor, double quantile, std::size_t min_edges) {
  std::vector<double> kept;
  for (std::size_t e = 0; e < result.residuals_sq.size(); ++e)
    if (!result.trusted[e] && result.inliers[e]) kept.push_back(result.residuals_sq[e]);
  return CalibratedThresholdSq(std::move(kept), factor, quantile, min_edges);
}

double CalibratedThresholdSq(std::vector<double> kept, double factor, double quantile, std::size_t min_edges) {
  if (kept.size() < std::max<std::size_t>(min_edges, 1)) return 0.0;
  const auto k = std::min(kept.size() - 1, static_cast<std::size_t>(quantile * static_cast<double>(kept.size())));
  std::nth_element(kept.begin(), kept.begin() + static_cast<std::ptrdiff_t>(k), kept.end());
  return factor * kept[k];
}

bool CalibrationAdvised(double calibrated_threshold_sq, double threshold_sq, const GncOptions& options) {
  return calibrated_threshold_sq > 0.0 && calibrated_threshold_sq >= options.calibration_floor * threshold_sq &&
         calibrated_threshold_sq < 0.5 * threshold_sq;
}

GncResult SolveRobustCertified(const PoseGraph& graph, const GncOptions& gnc, const CertifyOptions& certify,
                               const Poses* initial) {
  std::string error;
  ASAPP_CHECK(gnc.IsValid(&error)) << "invalid GncOptions: " << error;
  ASAPP_CHECK(certify.IsValid(graph.dim(), &error)) << "invalid CertifyOptions: " << error;
  const Clock::time_point start = Clock::now();
  const std::vector<bool> trusted =
      gnc.robust_odometry ? std::vector<bool>(graph.num_measurements(), false) : OdometryMask(graph);
  const auto robust_edges = static_cast<std::size_t>(std::count(trusted.begin(), trusted.end(), false));
  const double cbar2 = gnc.ThresholdSq(graph.dim(), robust_edges);
  auto finish = [&start](GncResult r) {  // every return: the total time, both runs
    r.seconds = Since(start);
    return r;
  };
  GncResult first = RunGnc(graph, gnc, certify, initial, trusted, cbar2, 1);
  first.threshold_sq_default = cbar2;
  // Calibration (gnc.h file comment): only for the default rule, after a run that converged. The
  // value is computed either way (without calibrate_threshold it is the callers' hint).
  const bool may_calibrate = gnc.threshold_sq == 0.0 && first.converged;
  const double calibrated = may_calibrate ? CalibratedThresholdSq(first, gnc.calibration_factor,
                                                                  gnc.calibration_quantile, gnc.calibration_min_edges)
                                          : 0.0;
  first.calibrated_threshold_sq = calibrated;
  first.calibration_advised = CalibrationAdvised(calibrated, cbar2, gnc);
  if (!gnc.calibrate_threshold || !first.calibration_advised) return finish(std::move(first));
  CertifyOptions rest = certify;  // what is left of the time limit
  rest.time_limit_s = certify.time_limit_s - Since(start);
  if (!(rest.time_limit_s > 0.0)) {
    first.message = "calibrated threshold " + std::to_string(calibrated) + " not tried: no time left";
    return finish(std::move(first));
  }
  // A pass 1 that ended with its plain solve leaves pass 2's plain solve nothing to do: start there.
  const Poses* start_2 = first.history.size() == 1 ? &first.poses : initial;
  GncResult second = RunGnc(graph, gnc, rest, start_2, trusted, calibrated, 2);
  if (!second.converged) {
    first.message = "the run at the calibrated threshold " + std::to_string(calibrated) + " stopped (" +
                    GncTerminationName(second.termination) + "); the default threshold's result is kept";
    return finish(std::move(first));
  }
  second.threshold_sq_default = cbar2;
  second.calibrated_threshold_sq = calibrated;
  second.calibrated = true;
  second.calibration_advised = true;
  second.stages += first.stages;
  second.solve_seconds += first.solve_seconds;
  for (const auto& [name, seconds] : first.solve_stages) second.solve_stages[name] += seconds;
  second.history.insert(second.history.begin(), first.history.begin(), first.history.end());
  return finish(std::move(second));
}

}  // namespace asapp
