/// \file
/// ProcessGncRounds: the GNC stages of a robust run in rounds when every robot runs in its own
/// process (mpi): the per-process counterpart of GncRounds (engine/team_gnc_rounds.h), with the
/// same rules (each robot's own stage test after every accepted trust-region step, owners set the
/// weights, a robot settles with the whole team binary, the calibration hint or restart). What
/// GncRounds reads from the other agents in memory travels over the rounds' CertificateLink:
/// - the stage test's inputs: one team sum of a small table, one row per robot (open, plain-stage
///   maximum r2, stage, binary, its block of the team gradient), from which every robot builds
///   what it knows of its peers (TeamResiduals) exactly as GncRounds does;
/// - the neighbours' separator values at the current iterate: the ones the objective's last
///   Linearize exchanged (RobotObjective::last_neighbour_values), not the loop's cache;
/// - the owners' weights, when some robot's changed (one team maximum says so): every robot's
///   owned shared-edge weights, endpoints as vertex ids (two 32-bit halves each, exact in a
///   double), gathered by a team sum of one block per robot; each robot takes its neighbours'
///   entries through the owner rule (Agent::TakeOwnerWeights), as from a separator message.
/// Every call is a collective: every robot of the team makes the same calls in the same order
/// (each branch is decided by team sums), and a link failure throws (the rounds end, as the
/// plain refinement's). docs/DESIGN.md "GNC stages in rounds". Internal to the engine.
#ifndef ASAPP_ENGINE_PROCESS_GNC_ROUNDS_H_
#define ASAPP_ENGINE_PROCESS_GNC_ROUNDS_H_

#include <vector>

#include "asapp/agent/agent.h"
#include "asapp/graph/pose_graph.h"
#include "asapp/solver/robot_certificate.h"
#include "asapp/solver/robot_objective.h"
#include "engine/team_gnc_rounds.h"

namespace asapp {

class ProcessGncRounds {
 public:
  /// `agent` is this robot's (robust enabled), `own_graph` the graph its view was cut from (its
  /// ids name the poses on the link), `link` the rounds' link; all outlive it. Switches the
  /// agent's stage schedule to steps, as GncRounds does, and keeps its state for a restart.
  ProcessGncRounds(Agent& agent, const PoseGraph& own_graph, int num_robots, CertificateLink& link);

  /// Some robot's weights may still change (one team maximum).
  bool Open();
  /// Every robot's stage test once at the objective's last Linearize (the agent holds that state).
  /// True when some robot's weights changed: then every robot holds its owners' new weights and
  /// has rebuilt its weighted problem (the rounds' objective must be rebuilt too).
  bool Pass(const RobotObjective& objective) { return Pass(objective, false); }
  /// At a point where the rounds converged (every gradient block counts as 0): passes until
  /// weights change (true) or nobody is open or a bounded number of passes changed nothing.
  bool Settle(const RobotObjective& objective);
  /// GncRounds::Recalibrate over the link: the kept residuals are pooled (scalars, no poses) and,
  /// with `restart`, every robot returns to its state at the rounds' start at cbar2_cal.
  bool Recalibrate(const RobotObjective& objective, bool restart);

  /// Passes, reweighs and the calibration's outcome (the same on every robot).
  const GncRoundsStats& stats() const { return stats_; }

 private:
  bool Pass(const RobotObjective& objective, bool converged);
  /// Every robot's rows (rows x cols, the same cols on every robot), in robot order: two team sums.
  std::vector<Matrix> Gather(const Matrix& mine, Index cols);
  /// The owners' weights to the other ends (see file comment).
  void ShareOwnerWeights();

  Agent& agent_;
  const PoseGraph& graph_;
  int num_robots_;
  CertificateLink& link_;
  Matrix start_;
  GncRoundsStats stats_;
};

}  // namespace asapp

#endif  // ASAPP_ENGINE_PROCESS_GNC_ROUNDS_H_
