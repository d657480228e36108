/// \file
/// Agent: one robot running ASAPP (paper §IV, Algorithm 1 seen from one robot).
///
/// It knows only its RobotView (own poses and measurements, shared edges, the ids of neighbours'
/// separators). Its state is X_a (r x (d+1)n_a); its cache holds the newest neighbour separators.
/// The executor drives it: Poll its transport (OnSeparators / OnStatus), TryAlign during the
/// spanning-tree initialisation, PublishSeparators every comm-period, Update on each Poisson
/// clock tick once ready(), PublishStatus periodically (which runs the termination test).
///
/// Update = Read (copy the cache, own X), Compute (local Riemannian gradient, preconditioned),
/// Update (retraction). It never waits for a peer.
///
/// Termination test: after each status period, the team is taken as converged when this robot's
/// and every live peer's latest local gradnorm are below grad_tol for `convergence_checks`
/// consecutive checks; a peer silent for `peer_timeout` seconds is left out (the robot continues
/// on its last separators), and a peer that announced `done` ends the run for everyone.
#ifndef ASAPP_AGENT_AGENT_H_
#define ASAPP_AGENT_AGENT_H_

#include <algorithm>
#include <atomic>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <ostream>
#include <string>

#include "asapp/agent/distributed_chordal.h"
#include "asapp/agent/robust_weights.h"
#include "asapp/agent/neighbour_cache.h"
#include "asapp/agent/sample_reservoir.h"
#include "asapp/geometry/pose.h"
#include "asapp/problem/local_problem.h"
#include "asapp/solver/local_gradient_step.h"
#include "asapp/solver/local_objective.h"
#include "asapp/transport/transport.h"

namespace asapp {

/// How the team's first estimate is formed (all distributed).
enum class InitMethod {
  kOdometry,      ///< each robot's own odometry, frames between robots unknown
  kSpanningTree,  ///< own trajectory (local chordal or odometry), then join robot 0's frame through shared loop closures
  kChordal,       ///< two-stage distributed chordal relaxation by block Jacobi (agent/distributed_chordal.h)
  kWarmStart,     ///< poses given (e.g. --initial), already in one frame
};

/// "odometry", "spanning-tree", "chordal", "warm-start"; and back (nullopt for an unknown name).
std::string InitMethodName(InitMethod method);
std::optional<InitMethod> ParseInitMethod(const std::string& name);

/// Which local update rule Update runs on each clock tick.
enum class LocalSolver {
  kGradient,     ///< One (safeguarded) preconditioned Riemannian gradient step: ASAPP (default).
  kTrustRegion,  ///< rtr_iterations RTR iterations on the local problem: the paper's Fig. 2 baseline.
};

/// "gradient" or "rtr"; and back (nullopt for an unknown name).
std::string LocalSolverName(LocalSolver solver);
std::optional<LocalSolver> ParseLocalSolver(const std::string& name);

/// Where an agent is in its life. Initialisation moves it forward only: kAligning (joining robot
/// 0's frame through a shared closure) -> kChordal (in the team frame, solving the distributed
/// chordal start; --init chordal only) -> kOptimising (Update may run once every neighbour's
/// separators are in: ready()). Convergence is not a phase: done() can be announced by a peer.
enum class AgentPhase {
  kAligning,
  kChordal,
  kOptimising,
};
/// "aligning", "chordal", "optimising".
std::string AgentPhaseName(AgentPhase phase);

/// Options of one agent.
struct AgentOptions {
  LocalStepOptions step;                     ///< The local gradient rule (also its preconditioner delta for RTR).
  LocalSolver local_solver = LocalSolver::kGradient;  ///< Which local update rule Update runs.
  int rtr_iterations = 10;                   ///< kTrustRegion: RTR outer iterations per update (>= 1).
  InitMethod init = InitMethod::kSpanningTree;  ///< Initialisation.
  double grad_tol = 1e-3;                    ///< Termination threshold on local gradnorms.
  int convergence_checks = 3;                ///< Consecutive passing checks needed.
  double peer_timeout = 5.0;                 ///< Seconds of silence before a peer is left out.
  bool local_chordal = true;                 ///< Spanning tree: own trajectory by a local chordal solve (else odometry).
  double alignment_max_angle_deg = 10.0;     ///< Agreement radius (rotation) of alignment candidates.
  double alignment_max_steps = 3.0;          ///< Agreement radius (translation) in typical odometry steps.
  /// Spanning tree: a robot joins through the aligned neighbours of least tree depth (hops from
  /// robot 0) it has heard, as breadth-first rounds would. Unless that is robot 0 itself or every
  /// neighbour was heard, it first waits this long (s) from the first possible join for others
  /// of that depth, so that the join, and with it the team's start, does not depend on which
  /// message arrived first (docs/DESIGN.md "Initialisation").
  double alignment_wait = 0.1;
  ChordalOptions chordal;                    ///< kChordal: tolerances of the Jacobi stages.
  RobustOptions robust;                      ///< --robust gnc-tls: the asynchronous GNC (agent/robust_weights.h).
  std::uint64_t seed = 1;                    ///< Telemetry sampling seed.

  bool IsValid(std::string* error) const;
};
std::ostream& operator<<(std::ostream& os, const AgentOptions& o);

/// Counters of one agent (docs/INTERFACES.md "Outputs of solve", summary.json "robots").
struct AgentTelemetry {
  std::uint64_t updates = 0;             ///< Local updates done.
  std::uint64_t messages_sent = 0;       ///< Separator and status messages sent.
  std::uint64_t messages_received = 0;   ///< Messages received (all kinds).
  std::uint64_t messages_rejected = 0;   ///< Received messages that failed validation.
  std::uint64_t bytes_sent = 0;          ///< Bytes sent.
  std::uint64_t bytes_received = 0;      ///< Bytes received.
  std::uint64_t init_messages_sent = 0;  ///< Messages sent before the robot was ready.
  SampleReservoir staleness_updates;     ///< Per update and neighbour: team updates since the copy.
  SampleReservoir staleness_s;           ///< Per update and neighbour: age of the copy, seconds.
  std::uint64_t robust_refactorizations = 0;  ///< Robust runs: local problems rebuilt for new weights.
  double robust_refactorize_seconds = 0.0;    ///< ... and the seconds that took (assembly + factorization).
};

/// One robot (see file comment).
class Agent : public MessageHandler {
 public:
  /// `lift` is the team's common r x d lift (robot 0's, shared at start-up).
  Agent(const RobotView& view, int num_robots, const AgentOptions& options, const Matrix& lift);

  /// Local estimate (odometry tree or warm start from `global_estimate`), lifting, and the
  /// preconditioner factorization. False with a message on failure.
  bool Initialize(const Poses* global_estimate, std::string* error);

  int robot() const { return view_.robot; }
  const RobotView& view() const { return view_; }
  const LocalProblem& problem() const { return problem_; }
  /// The view problem() was built from: view() with the robust weights applied (robust runs), else
  /// view() itself. Agent thread, or after the run.
  RobotView problem_view() const { return robust_.enabled() ? robust_.WeightedView() : view_; }
  const AgentOptions& options() const { return options_; }

  // --- communication path -------------------------------------------------------------------
  void OnSeparators(const SeparatorMessage& message) override;
  void OnStatus(const StatusMessage& message) override;
  /// Sends the separators (only once aligned). `global_stamp`: team update count, or 0.
  void PublishSeparators(Transport& transport, double now, std::uint64_t global_stamp);
  /// Runs the termination test, then sends the status.
  void PublishStatus(Transport& transport, double now);

  // --- optimisation loop --------------------------------------------------------------------
  /// One initialisation step until aligned: TryAlign for the spanning tree, a Jacobi step for
  /// chordal. True when the robot has new values worth publishing (or just aligned).
  /// `now`: the executor's clock, for alignment_wait (without it the robot never waits).
  bool InitStep(double now = std::numeric_limits<double>::infinity());
  /// Spanning-tree step: aligns to the team frame through the aligned neighbours of least tree
  /// depth (see AgentOptions::alignment_wait).
  bool TryAlign(double now = std::numeric_limits<double>::infinity());
  /// Hops from robot 0 of the robot's spanning-tree join (0 for robot 0 and warm starts).
  int tree_depth() const { return tree_depth_; }
  /// Jacobi steps of the distributed chordal initialisation so far (0 for other methods).
  int chordal_iterations() const { return chordal_iterations_; }
  AgentPhase phase() const { return phase_; }
  /// In phase kChordal: the robot's part of the distributed chordal solve, for a driver that
  /// runs it in Krylov mode (agent/chordal_krylov.h; the next InitStep then takes its estimate).
  /// Null in every other phase.
  DistributedChordal* chordal_part() { return phase_ == AgentPhase::kChordal ? chordal_.get() : nullptr; }
  /// Krylov mode without the spanning tree: moves a robot still aligning (its chordal part not
  /// stepped yet) into phase kChordal, its part starting from its own frame's estimate; the
  /// conjugate gradients converge to the same team-frame solution from any start. Only when
  /// CanSkipAlignmentForKrylov (the robot has an untouched chordal part).
  void SkipAlignmentForKrylov();
  bool CanSkipAlignmentForKrylov() const;
  /// Counts initialisation traffic that a driver exchanged on the robot's behalf.
  void CountInitTraffic(std::uint64_t messages, std::uint64_t bytes) {
    telemetry_.messages_sent += messages;
    telemetry_.init_messages_sent += messages;
    telemetry_.bytes_sent += bytes;
  }
  /// Counts optimisation traffic that a driver exchanged on the robot's behalf (rounds).
  void CountRoundTraffic(std::uint64_t messages, std::uint64_t bytes) {
    telemetry_.messages_sent += messages;
    telemetry_.bytes_sent += bytes;
  }
  /// In the team frame with its initialisation finished (phase kOptimising).
  bool aligned() const { return phase_ == AgentPhase::kOptimising; }
  /// Aligned and every neighbour separator received: Update may run.
  bool ready() const;
  /// ready(), and the newest status of every other robot of the team says it is ready too: the
  /// team's initialisation is over (nobody needs an initialisation value any more).
  bool team_ready() const;
  /// One Read-Compute-Update step at time `now`; `global_updates`: team count (0 if unknown).
  LocalStepResult Update(double now, std::uint64_t global_updates);
  /// The team converged (own test or a peer's announcement).
  bool done() const { return done_.load(std::memory_order_relaxed); }
  /// Updates done so far; safe to read from another thread while the agent runs.
  std::uint64_t updates() const { return update_count_.load(std::memory_order_relaxed); }
  /// Latest local gradnorm (infinity before the first update).
  double last_gradnorm() const { return last_gradnorm_; }
  /// The local gradnorm that the termination test uses: the larger of the last one and the one
  /// of the first update after neighbour values last changed. Right after fresh values the local
  /// gradnorm measures the coupling with the neighbours; later updates on the same (stale) values
  /// only solve the local problem, so with a comm-period of many updates the last gradnorm alone
  /// falls far below the team's while the team is still far from converged.
  double fresh_gradnorm() const { return std::max(last_gradnorm_, fresh_gradnorm_); }
  /// Updates in a row, up to the last one, that found no new neighbour values (0 when the last
  /// update used values that had just changed). Agent thread only.
  int updates_on_same_values() const { return updates_on_same_values_; }
  /// Updates made so far on the neighbour values the next update would read (0 when new ones
  /// arrived since the last update). Agent thread only.
  int updates_on_current_values() const { return cache_changed_ ? 0 : updates_on_same_values_ + 1; }

  // --- evaluation (in-process executors, final gather) ---------------------------------------
  /// Thread-safe copy of X_a.
  void CopyState(Matrix* X_a) const;
  /// Overwrites X_a (tests, warm restarts). Not for use while Update runs in another thread.
  void SetState(const Matrix& X_a);
  /// The team's agreed change of rank (the staircase, engine/team_verify.h): X_a becomes the
  /// given state of rank X_a.rows() >= the current rank (same columns), the lift gains zero rows,
  /// the neighbour cache is emptied and expects messages of the new rank only, and the
  /// termination test starts over (own passes, peers' statuses). Not while Update runs.
  void Relift(const Matrix& X_a);
  int rank() const { return static_cast<int>(lift_.rows()); }
  const AgentTelemetry& telemetry() const { return telemetry_; }
  /// The robot's edge weights (robust runs; disabled otherwise). Agent thread, or after the run.
  const RobustWeights& robust() const { return robust_; }
  /// Its GNC stage and owned rejected edges, safe to read from another thread (progress lines).
  int robust_stage() const { return robust_stage_.load(std::memory_order_relaxed); }
  int robust_rejected() const { return robust_rejected_.load(std::memory_order_relaxed); }
  bool robust_settled() const { return robust_settled_.load(std::memory_order_relaxed); }
  /// Robust runs whose pose solver between stage ends is the team's rounds
  /// (engine/team_gnc_rounds.h): the stage test an update would run (RobustWeights::AfterUpdate),
  /// at its state, its cache and `gradnorm` (its block of the team's gradient); `team` is what it
  /// knows of its peers. True when its owned weights changed. Not while Update runs.
  bool RobustAfterRound(double gradnorm, const TeamResiduals& team);
  /// The same at neighbour values `Xhat` (LocalProblem order) instead of its cache: a process
  /// executor's rounds (engine/process_gnc_rounds.h) hold them from their last exchange.
  bool RobustAfterRound(double gradnorm, const TeamResiduals& team, const Matrix& Xhat);
  /// The weights `sender` owns on the shared edges with this robot (RobustWeights::OnWeights),
  /// outside a message: a process executor's rounds gather them over their link. False, and
  /// nothing applied, for an entry the owner rule refuses. Not while Update runs.
  bool TakeOwnerWeights(int sender, const std::vector<EdgeWeight>& entries);
  /// New weights (its own or an owner's) since the last look: rebuilds the local problem and its
  /// factor, as the next update would. True when it did. Not while Update runs.
  bool ApplyWeightChanges();
  /// r2 of the owned candidate edges it keeps, at its state and its cache (RobustWeights::
  /// KeptResidualsSq). Not while Update runs.
  std::vector<double> RobustKeptResidualsSq();
  /// The same at neighbour values `Xhat` (LocalProblem order).
  std::vector<double> RobustKeptResidualsSq(const Matrix& Xhat) const;
  /// Its GNC from the start at `threshold_sq` (RobustWeights::Restart); the next
  /// ApplyWeightChanges rebuilds its problem. Not while Update runs.
  void RestartRobust(double threshold_sq);
  /// Its GNC stages count `min_updates`..`max_updates` calls of the stage test from now on, and
  /// end at `relative_decrease` of their first gradnorm (RobustWeights::SetStageSchedule).
  void ScheduleRobustStages(int min_updates, int max_updates, double relative_decrease) {
    robust_.SetStageSchedule(min_updates, max_updates, relative_decrease);
  }
  /// Time of the first update (none before).
  std::optional<double> first_update_time() const { return first_update_time_; }

 private:
  void SetOwnPoses(const Poses& team_poses);
  /// The plain-stage residual maxima its peers published (robust runs).
  TeamResiduals PeerResiduals(double now) const;
  /// The GNC stage test after an update or a round (robust runs, not settled): true when its
  /// owned weights changed.
  bool RobustStageTest(double gradnorm, const TeamResiduals& team, double now);
  /// (Re)initializes the configured stepper on problem_ (its factorization); false with the reason.
  bool InitializeStepper(std::string* message);
  /// Rebuilds the local problem (and the stepper's factor) from the current edge weights.
  void RebuildWeightedProblem();
  /// The spanning tree placed the robot in the team frame at `team_poses`.
  void Joined(const Poses& team_poses);
  /// Joined the neighbours' lifted frame: own pose k is [F R_k, F t_k + c] (see FitLiftedFrame).
  void JoinedLifted(const Matrix& F, const Vector& c);

  RobotView view_;
  int num_robots_;
  AgentOptions options_;
  Matrix lift_;
  LocalProblem problem_;
  LocalGradientStepper stepper_;    // kGradient
  LocalRtrStepper rtr_stepper_;     // kTrustRegion
  NeighbourCache cache_;
  RobustWeights robust_;
  double robust_stage_start_ = -std::numeric_limits<double>::infinity();  // clock at its GNC stage's start
  std::atomic<bool> robust_settled_{true};
  std::atomic<int> robust_stage_{0}, robust_rejected_{0};  // mirrors for other threads
  Poses local_estimate_;   // own poses in the robot's own frame (initialisation)
  std::unique_ptr<DistributedChordal> chordal_;  // kChordal, until aligned
  SeparatorMessage lifted_in_;                   // kChordal: a neighbour's [R t] lifted for the cache
  int chordal_iterations_ = 0;
  std::optional<double> chordal_start_;          // kChordal: time of the first Jacobi step
  AgentPhase phase_ = AgentPhase::kAligning;
  std::atomic<bool> done_{false};              // read by the executor's monitor thread
  std::atomic<std::uint64_t> update_count_{0};  // mirror of telemetry_.updates for other threads
  std::vector<Index> separator_columns_;        // local block of each separator (publication)
  int consecutive_passes_ = 0;
  double last_gradnorm_ = std::numeric_limits<double>::infinity();
  double fresh_gradnorm_ = std::numeric_limits<double>::infinity();  // see fresh_gradnorm()
  bool cache_changed_ = true;  // neighbour values applied since the last update (agent thread)
  int tree_depth_ = 0;
  std::optional<double> join_possible_since_;  // TryAlign's wait
  int updates_on_same_values_ = 0;
  double clock_ = 0.0;      // latest time the executor gave us
  std::optional<double> start_time_;  // first status
  std::optional<double> first_update_time_;
  std::uint64_t separator_sequence_ = 0, status_sequence_ = 0;
  std::vector<std::optional<StatusMessage>> peer_status_;  // newest per robot
  std::vector<double> peer_status_time_;                     // local clock at receipt
  std::vector<int> peer_done_streak_;                        // consecutive statuses with done, per robot
  static constexpr int kDoneConfirmations = 2;               // a peer's done counts after this many

  mutable std::mutex state_mutex_;  // guards X_a_ against concurrent CopyState
  Matrix X_a_;
  Matrix work_, Xhat_;
  std::vector<NeighbourEntry> entries_;
  SeparatorMessage outgoing_;
  AgentTelemetry telemetry_;
};

}  // namespace asapp

#endif  // ASAPP_AGENT_AGENT_H_
