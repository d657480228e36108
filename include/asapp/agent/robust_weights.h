/// \file
/// RobustWeights: one robot's side of the asynchronous GNC-TLS (`--robust gnc-tls` on solve),
/// the distributed form of solver/gnc.h with the same primitives (solver/tls_weights.h).
///
/// Which edges: the robot's view holds its private edges and the shared edges to its neighbours.
/// Candidates for reweighting are the loop closures (odometry, i -> i+1 of one robot, keeps weight
/// 1 unless robust_odometry). Every edge has one owner: a private edge its robot, a shared edge the
/// lower robot id of its two ends. The owner computes the weight; the other end of a shared edge
/// uses the owner's latest published weight (1 until it has heard one).
///
/// Schedule, per robot and never in rounds (the one agreed number is mu0, below): a stage is a stretch of local updates on fixed
/// weights. It ends after at least min_stage_updates updates once the robot's local gradnorm and the
/// ones its live neighbours last reported (status messages) are below stage_relative_decrease
/// times its first local gradnorm in the stage or below stage_gradnorm, and at the latest after
/// max_stage_updates updates. Waiting for the neighbours' gradnorms matters: a robot whose own
/// problem converged against neighbours that still move would measure residuals of a solution
/// that is not yet the current weights' (measured: twice the rejections of the centralized GNC).
/// A robot never ends a stage while a peer whose weights are not final is at a lower stage (their
/// status messages carry the stage): robots stay within one stage of each other without idling.
/// At the end of a stage the robot measures r2 of its owned candidates at its own poses and its
/// cached neighbour values (the lifted edge cost kappa ||Y_j - Y_i R||^2 + tau ||p_j - p_i -
/// Y_i t||^2, which is the SE(d) residual once the iterate has rank d) and then:
///   stage 0 (plain weights): the robot publishes its largest r2 (status messages) and goes on at
///     the plain weights until every live peer has published its own; then, if the team's largest
///     r2 is <= cbar2, settled, all weights stay 1 (the centralized GNC's clean-graph exit), else
///     mu = mu0 = InitialMu of the team's largest r2 (as the centralized GNC's, from the whole
///     graph's residuals) and the first weights, also on a robot whose own r2 are all small;
///   stage k >= 1: the weights of this stage were binary (within weight_tolerance) and so were its
///     peers' (TeamResiduals::peers_binary): settled, each weight rounded to 0 or 1 (an outlier's
///     leftover 1e-4 would still pull the solution); else mu <- mu_factor mu and new weights
///     TlsWeight(r2, cbar2, mu).
/// A settled robot keeps its weights. cbar2 is threshold_sq or the chi-square rule over the team's
/// candidate count (team_candidates, DefaultTlsThresholdSq). Weights below weight_floor enter
/// the local problem as weight_floor (kappa, tau > 0 is the measurements' invariant).
#ifndef ASAPP_AGENT_ROBUST_WEIGHTS_H_
#define ASAPP_AGENT_ROBUST_WEIGHTS_H_

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "asapp/common/types.h"
#include "asapp/graph/pair_edges.h"
#include "asapp/graph/partition.h"
#include "asapp/transport/messages.h"

namespace asapp {

/// Options of the robots' asynchronous GNC-TLS (file comment).
struct RobustOptions {
  bool enabled = false;             ///< --robust gnc-tls
  double threshold_sq = 0.0;        ///< cbar2; 0: the chi-square rule (confidence, team_candidates)
  double confidence = 0.99;         ///< Family-wise confidence of the default threshold.
  std::size_t team_candidates = 0;  ///< Candidate edges of the whole team (0: this robot's own count).
  double mu_factor = 1.4;           ///< mu grows by this factor per stage (> 1).
  double weight_tolerance = 1e-4;   ///< "Binary": every weight within this of 0 or 1.
  /// Smallest weight put into the local problem: an effective zero (a rejected edge adds nothing
  /// representable to Q) that keeps kappa, tau > 0. docs/DESIGN.md "Asynchronous GNC" (1e-9
  /// left a pull of the outliers and, where they were the only links, a soft mode).
  double weight_floor = 1e-300;
  bool robust_odometry = false;     ///< Also reweight odometry edges.
  bool symbol_keys = false;         ///< The graph uses symbol keys (then no shared edge is odometry).
  int min_stage_updates = 10;       ///< Updates per stage at least.
  int max_stage_updates = 1000;     ///< Updates per stage at most.
  double stage_relative_decrease = 0.01;  ///< End a stage once the gradnorm fell to this fraction ...
  double stage_gradnorm = 0.0;      ///< ... or below this (absolute).
  int max_stages = 100;             ///< Weighted stages at most; then the robot settles as it is.

  bool IsValid(std::string* error) const;
};

/// What a robot knows of its peers' plain-stage residuals (their status messages).
struct TeamResiduals {
  bool all_reported = true;  ///< Every live peer has published its stage-0 max r2.
  double max_r2 = 0.0;       ///< The largest of those.
  /// The largest local gradnorm the live neighbours last reported (infinity before they did).
  double neighbour_gradnorm = 0.0;
  /// The lowest GNC stage of the live peers whose weights are not final (a large number when none).
  int min_open_stage = 1 << 30;
  /// Every live peer's weights are final or were binary in its last stage. The asynchronous loop
  /// leaves it true (each robot settles on its own weights); the team's rounds
  /// (engine/team_gnc_rounds.h) know it, and a robot there settles only with the whole team
  /// binary, as the centralized GNC stops: before, a robot froze its weights while its peers'
  /// outliers still bent the map (CSAIL with 10% planted, seed 2: one inlier rejected for good at
  /// a residual that ended 40x below the threshold).
  bool peers_binary = true;
};

/// One robot's edge weights (file comment). Edges are the view's private edges, then its shared
/// edges, in the view's order.
class RobustWeights {
 public:
  RobustWeights() = default;
  RobustWeights(const RobotView& view, const RobustOptions& options);

  bool enabled() const { return options_.enabled; }
  /// The view with every edge's kappa and tau times its weight (floored).
  RobotView WeightedView() const;
  /// Weights changed since the last TakeChange() (the local problem must be rebuilt).
  bool TakeChange();

  /// After a local update with local gradnorm `gradnorm`, at own poses X_a and neighbour values
  /// Xhat (the local problem's order): ends the stage when due (file comment). True when owned
  /// weights changed.
  bool AfterUpdate(double gradnorm, const Matrix& X_a, const Matrix& Xhat, const TeamResiduals& team);

  /// A stage's update counts and relative decrease (RobustOptions::min_stage_updates,
  /// max_stage_updates, stage_relative_decrease) from now on: the team's rounds
  /// (engine/team_gnc_rounds.h) count accepted trust-region steps, not updates.
  void SetStageSchedule(int min_updates, int max_updates, double relative_decrease) {
    options_.min_stage_updates = min_updates;
    options_.max_stage_updates = max_updates;
    options_.stage_relative_decrease = relative_decrease;
  }

  /// r2 of the owned candidates it keeps (weight >= 0.5) at own poses X_a and neighbour values
  /// Xhat: its share of a threshold calibration (engine/team_gnc_rounds.h).
  std::vector<double> KeptResidualsSq(const Matrix& X_a, const Matrix& Xhat) const;
  /// GNC from the start at threshold `threshold_sq`: every candidate weight 1 (owned and held:
  /// the whole team restarts together), the plain stage, not settled unless it owns no candidate.
  void Restart(double threshold_sq);

  /// The weights of the shared edges this robot owns, for its separator message.
  void FillMessage(std::vector<EdgeWeight>* out) const;
  /// Takes the weights `sender` published for the shared edges it owns with this robot (entries
  /// for other robots' edges are ignored). False, and nothing applied, when an entry names an
  /// edge with this robot that the sender does not own or that does not exist, or has a weight
  /// outside [0, 1].
  bool OnWeights(int sender, const std::vector<EdgeWeight>& entries);
  /// Its candidate edges' current weights, for the end-of-run gather of a process executor:
  /// `owned` the ones it sets (private, then shared), `held` the owners' weights it uses for the
  /// shared edges another robot owns. Edges named as in the view (global pose indices).
  void ReportWeights(std::vector<EdgeWeight>* owned, std::vector<EdgeWeight>* held) const;

  /// Own GNC ended (or nothing to reweigh): the owned weights are final.
  bool settled() const { return settled_; }
  /// Its owned weights were binary in its last weighted stage (settled or not).
  bool binary() const { return binary_; }
  int stage() const { return stage_; }
  double mu() const { return mu_; }
  double threshold_sq() const { return threshold_sq_; }
  /// Largest r2 of its owned candidates when its plain stage ended (negative before; 0 without any).
  double plain_max_r2() const { return plain_max_r2_; }
  /// Current weight, owner robot and candidacy of every edge (private, then shared).
  const std::vector<double>& weights() const { return weights_; }
  const std::vector<int>& owners() const { return owner_; }
  bool candidate(std::size_t e) const { return candidate_[e]; }
  /// Owned candidate edges with weight < 0.5.
  std::size_t rejected_owned() const;

 private:
  /// Ends the stage unless the plain stage still waits for its peers' residuals (returns false
  /// then); `weights_changed` tells whether an owned weight moved.
  bool EndStage(const Matrix& X_a, const Matrix& Xhat, const TeamResiduals& team, bool* weights_changed);
  /// Local block (own poses first, then neighbour poses) of global pose `pose`.
  Index LocalBlock(std::size_t pose) const;
  const RelativeMeasurement& Edge(std::size_t e) const;
  /// r2 of every owned candidate (owned_candidates_ order) at X_a and Xhat.
  std::vector<double> OwnedResidualsSq(const Matrix& X_a, const Matrix& Xhat) const;

  RobotView view_;
  RobustOptions options_;
  std::vector<double> weights_;
  std::vector<int> owner_;
  std::vector<bool> candidate_;
  std::vector<std::size_t> owned_candidates_;
  PairEdges shared_by_pair_;  // (i, j) -> its shared edges, in view order
  double threshold_sq_ = 0.0;
  double mu_ = 0.0;
  double plain_max_r2_ = -1.0;
  int stage_ = 0;
  int stage_updates_ = 0;
  double stage_first_gradnorm_ = 0.0;
  bool settled_ = true;
  bool binary_ = false;
  bool changed_ = false;
};

}  // namespace asapp

#endif  // ASAPP_AGENT_ROBUST_WEIGHTS_H_
