// GNC stages with the team's rounds as the pose solver (see engine/team_gnc_rounds.h).
#include "engine/team_gnc_rounds.h"

#include <algorithm>
#include <utility>

#include "asapp/engine/solve_result.h"
#include "asapp/solver/gnc.h"
#include "asapp/solver/team_objective.h"

namespace asapp {

GncRounds::GncRounds(Team& team) : team_(team), start_(static_cast<std::size_t>(team.size())) {
  for (int a = 0; a < team_.size(); ++a) {
    team_.agent(a).ScheduleRobustStages(kGncRoundsMinSteps, kGncRoundsMaxSteps, kGncRoundsRelativeDecrease);
    team_.agent(a).CopyState(&start_[static_cast<std::size_t>(a)]);
  }
}

bool GncRoundsStats::Calibrate(std::vector<double> kept, double threshold_sq, bool restart) {
  const GncOptions rule;  // the centralized calibration's constants
  calibrated_threshold_sq = CalibratedThresholdSq(std::move(kept), rule.calibration_factor, rule.calibration_quantile,
                                                  rule.calibration_min_edges);
  calibration_advised = CalibrationAdvised(calibrated_threshold_sq, threshold_sq, rule);
  calibrated = restart && calibration_advised;
  return calibrated;
}

void GncRoundsStats::Fill(RefineReport* report) const {
  report->gnc_passes = passes;
  report->gnc_reweighs = reweighs;
  report->gnc_calibrated = calibrated;
  report->gnc_calibrated_threshold_sq = calibrated_threshold_sq;
  report->gnc_calibration_advised = calibration_advised;
}

bool RoundsEndedAtRest(RtrTerminationReason t) {
  return t == RtrTerminationReason::kGradientTolerance || t == RtrTerminationReason::kStagnation ||
         t == RtrTerminationReason::kTrustRegionTooSmall;
}

bool GncRounds::Recalibrate(double now, bool restart) {
  if (stats_.tried_calibration || open()) return false;
  stats_.tried_calibration = true;
  team_.ExchangeSeparatorsOnce(now);  // every cache at the final state
  std::vector<double> kept;
  double threshold = 0.0;
  for (int a = 0; a < team_.size(); ++a) {
    const std::vector<double> r2 = team_.agent(a).RobustKeptResidualsSq();
    kept.insert(kept.end(), r2.begin(), r2.end());
    threshold = std::max(threshold, team_.agent(a).robust().threshold_sq());
  }
  if (!stats_.Calibrate(std::move(kept), threshold, restart)) return false;
  for (int a = 0; a < team_.size(); ++a) {
    team_.agent(a).SetState(start_[static_cast<std::size_t>(a)]);
    team_.agent(a).RestartRobust(stats_.calibrated_threshold_sq);
    team_.agent(a).ApplyWeightChanges();
  }
  team_.ExchangeSeparatorsOnce(now);
  return true;
}

bool GncRounds::open() const {
  for (int a = 0; a < team_.size(); ++a)
    if (team_.agent(a).robust().enabled() && !team_.agent(a).robust().settled()) return true;
  return false;
}

TeamResiduals GncRounds::PeersOf(int a, const TeamObjective& objective, bool converged) const {
  TeamResiduals t;
  for (int b = 0; b < team_.size(); ++b) {
    if (b == a) continue;
    const RobustWeights& w = team_.agent(b).robust();
    if (w.plain_max_r2() < 0.0) {
      t.all_reported = false;
    } else {
      t.max_r2 = std::max(t.max_r2, w.plain_max_r2());
    }
    if (!w.settled()) t.min_open_stage = std::min(t.min_open_stage, w.stage());
    if (!w.settled() && !w.binary()) t.peers_binary = false;
  }
  if (converged) return t;  // neighbour_gradnorm 0
  for (int b : team_.views()[static_cast<std::size_t>(a)].neighbours)
    t.neighbour_gradnorm = std::max(t.neighbour_gradnorm, objective.block_gradient_norm(b));
  return t;
}

bool GncRounds::Pass(const TeamObjective& objective, double now, bool converged) {
  if (!open()) return false;  // every robot settled: no test, no exchange
  ++stats_.passes;
  team_.ExchangeSeparatorsOnce(now);  // every cache at the current state
  bool changed = false;
  for (int a = 0; a < team_.size(); ++a)
    changed = team_.agent(a).RobustAfterRound(converged ? 0.0 : objective.block_gradient_norm(a),
                                              PeersOf(a, objective, converged)) ||
              changed;
  if (!changed) return false;
  ++stats_.reweighs;
  team_.ExchangeSeparatorsOnce(now);  // the owners' new weights to the other ends
  for (int a = 0; a < team_.size(); ++a) team_.agent(a).ApplyWeightChanges();
  return true;
}

bool GncRounds::Settle(const TeamObjective& objective, double now) {
  // Each pass is one look per robot; a stage needs kGncRoundsMinSteps looks, and a robot held
  // back by a peer at a lower stage (the stage skew rule) moves once that peer has.
  const int bound = kGncRoundsMinSteps + 2 * team_.size() + 2;
  for (int k = 0; k < bound && open(); ++k)
    if (Pass(objective, now, /*converged=*/true)) return true;
  return false;
}

}  // namespace asapp
