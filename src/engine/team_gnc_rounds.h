/// \file
/// GncRounds: the GNC stages of a robust in-process run (threads; sim with --refine rtr) with the
/// team's trust-region rounds (engine/team_refine.h) as the pose solver between the stage ends.
/// The weights stay each robot's, decided by the rule of the asynchronous loop
/// (agent/robust_weights.h): after every accepted step each robot that is not settled runs its own
/// stage test (its block of the team gradient and its neighbours' blocks fell to
/// kGncRoundsRelativeDecrease of the stage's first, at least two looks, counted in steps) and, when it passes, reweighs the
/// candidate edges it owns from its own poses and its neighbours' separators; a robot whose weights
/// are binary settles once every open peer's are binary too. The owners' new
/// weights reach the other ends with the next exchange, and the rounds go on over the robots'
/// new weighted problems. Nothing makes a robot's weights wait for another robot's decision; the
/// rounds themselves are synchronous. docs/DESIGN.md "GNC stages in rounds".
#ifndef ASAPP_ENGINE_TEAM_GNC_ROUNDS_H_
#define ASAPP_ENGINE_TEAM_GNC_ROUNDS_H_

#include <vector>

#include "asapp/agent/robust_weights.h"
#include "asapp/solver/riemannian_trust_region.h"
#include "engine/team.h"

namespace asapp {

class TeamObjective;
struct RefineReport;

/// What a team's GNC stages in rounds did (GncRounds here, ProcessGncRounds one robot per
/// process): the report's counters and the calibration's outcome.
struct GncRoundsStats {
  int passes = 0;    ///< Stage-test passes.
  int reweighs = 0;  ///< ... that changed weights.
  bool tried_calibration = false;
  bool calibrated = false;           ///< The robots ran their GNC again at calibrated_threshold_sq.
  bool calibration_advised = false;  ///< The calibration rule fired (with or without the restart).
  double calibrated_threshold_sq = 0.0;  ///< 0: not computed.
  /// The calibration rule of solver/gnc.h (GncOptions' defaults) on the r2 of the closures the
  /// whole team kept (`kept`, pooled) at the threshold the robots used: records the value and
  /// whether the rule fired; true when the robots must restart there (`restart` and it fired).
  bool Calibrate(std::vector<double> kept, double threshold_sq, bool restart);
  /// The report's gnc_* fields.
  void Fill(RefineReport* report) const;
};

/// The rounds ended where the robots' due stage tests may run: at the gradient tolerance, or as
/// far as the arithmetic goes (a step gains nothing, the radius collapsed).
bool RoundsEndedAtRest(RtrTerminationReason termination);

/// Accepted steps per stage in rounds: at least (the first look records the stage's first
/// gradnorm), at most (then the stage ends whatever the gradients).
constexpr int kGncRoundsMinSteps = 2;
constexpr int kGncRoundsMaxSteps = 200;
/// A stage in rounds ends once the gradients fell to this fraction of its first (or below the
/// local tolerance): nearly converged, as the centralized GNC's certified stages; the rounds
/// converge superlinearly, so it costs few steps over the loop's 1% (measured on CSAIL with
/// 30% planted, seed 1: exact at 1e-4 and 1e-3, two inliers lost at 1e-2; kitti_00 20% and 30%,
/// 3 seeds: exact at all three, 15-26 s).
constexpr double kGncRoundsRelativeDecrease = 1e-4;

class GncRounds {
 public:
  /// Switches every robot's stage schedule to steps (kGncRoundsMinSteps, kGncRoundsMaxSteps,
  /// kGncRoundsRelativeDecrease).
  explicit GncRounds(Team& team);

  /// Some robot's weights may still change.
  bool open() const;
  /// Every unsettled robot's stage test once at the team's current state (the agents hold it;
  /// their caches are refreshed first), with `objective`'s gradient blocks from its last
  /// Linearize at that state. When weights changed, one more exchange carries the owners' weights
  /// and every robot rebuilds its weighted problem; returns true then (the rounds' objective must
  /// be rebuilt too).
  bool Pass(const TeamObjective& objective, double now) { return Pass(objective, now, false); }
  /// At a point where the rounds converged (to their tolerance, or as far as the arithmetic goes:
  /// every gradient block then counts as 0): passes until weights change (true) or no robot is
  /// open or a bounded number of passes changed nothing (false).
  bool Settle(const TeamObjective& objective, double now);
  /// --gnc-calibrate, once every robot settled at the default threshold: the r2 of the candidate
  /// edges each robot kept are pooled (scalars, no poses), cbar2_cal = calibration_factor x their
  /// calibration_quantile quantile (GncOptions' defaults, the centralized rule of solver/gnc.h);
  /// when that is below half the threshold used (and at least calibration_floor of it, with at
  /// least calibration_min_edges kept edges), every robot returns to its state at the start of the
  /// rounds and runs its GNC again from the plain stage at cbar2_cal. True when it did; once per run.
  /// With `restart` false only cbar2_cal and calibration_advised() are computed (the hint of a
  /// run without --gnc-calibrate).
  bool Recalibrate(double now, bool restart = true);
  /// Passes, reweighs and the calibration's outcome (the report).
  const GncRoundsStats& stats() const { return stats_; }

 private:
  /// What robot a knows of its peers: their plain-stage maxima and stages (as their status
  /// messages would carry), its neighbours' gradient blocks.
  TeamResiduals PeersOf(int a, const TeamObjective& objective, bool converged) const;
  bool Pass(const TeamObjective& objective, double now, bool converged);

  Team& team_;
  std::vector<Matrix> start_;  // every robot's state when the rounds began
  GncRoundsStats stats_;
};

}  // namespace asapp

#endif  // ASAPP_ENGINE_TEAM_GNC_ROUNDS_H_
