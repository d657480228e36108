/// \file
/// The lifecycle of one robot in a process executor (one robot per MPI rank or LCM process), and
/// the collectives it needs from the executor. Internal to the engine (not installed).
///
///   start    ShareStepFacts (team-wide step inputs) -> ChooseStep; ShareLift (robot 0's draw
///            reaches everyone); the agent initialises; AllOk (every robot set up)
///   run      BeginLoop opens what the loop needs and names the transport; RunAgentLoop in
///            process mode, with EachIteration once per driver pass (snapshots, hellos, stops);
///            EndLoop
///   verify   --verify: the team's certificate over OpenCertificateLink and, at a saddle, the
///            staircase: Relift, then BeginLoop / RunAgentLoop / EndLoop again (process_verify.h)
///   end      Gather hands this robot's RobotFinal over; robot 0 receives the team's and
///            AssembleTeamResult turns it into the SolveResult the in-process executors give
///
/// MpiTeam (mpi_team.h) implements the collectives with MPI calls; LcmTeam (lcm_team.h) with
/// LCM messages, timeouts and robot 0 as the meeting point. docs/ARCHITECTURE.md has the picture.
#ifndef ASAPP_ENGINE_PROCESS_TEAM_H_
#define ASAPP_ENGINE_PROCESS_TEAM_H_

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "asapp/agent/agent.h"
#include "asapp/engine/agent_loop.h"
#include "engine/agent_setup.h"
#include "asapp/engine/solve_options.h"
#include "asapp/engine/solve_result.h"
#include "asapp/graph/partition.h"
#include "asapp/graph/pose_graph.h"
#include "asapp/problem/lifted_problem.h"
#include "asapp/solver/robot_certificate.h"
#include "asapp/transport/transport.h"

namespace asapp {

/// What one robot hands over at the end of its run.
struct RobotFinal {
  RobotReport report;                   ///< Counters, termination, times on the team clock.
  std::string message;                  ///< Why it failed (may be empty).
  std::vector<std::uint64_t> pose_ids;  ///< Vertex ids of its poses.
  Matrix X;                             ///< r x (d+1)k lifted poses, in pose_ids order.
  /// --robust: its candidate edges' weights, endpoints as vertex ids (RobustWeights::ReportWeights).
  std::vector<EdgeWeight> owned_weights, held_weights;
};

/// What robot 0 holds of the team at the end.
struct TeamFinal {
  std::vector<RobotFinal> robots;  ///< Robot order, one per robot.
  std::vector<TraceSample> trace;  ///< Global metrics during the run, times on the team clock.
};

/// The collectives of a process executor (see file comment). Calls come in the order listed.
class TeamCollectives {
 public:
  virtual ~TeamCollectives() = default;
  /// The team's step inputs; *measured_rate_hz: updates per second for --rate 0 (else 0).
  virtual TeamStepFacts ShareStepFacts(const RobotView& view, double* measured_rate_hz) = 0;
  /// Robot 0 draws the lift (DrawTeamLift) and every robot gets it; false with *error if not.
  virtual bool ShareLift(int r, int d, Matrix* lift, std::string* error) = 0;
  /// True when every robot's `ok` is; *error then (or on failure) carries the first failure.
  virtual bool AllOk(bool ok, std::string* error) = 0;
  /// The agent is initialised: the transport its loop runs on, or null with *error.
  virtual Transport* BeginLoop(Agent& agent, std::string* error) = 0;
  /// Once per driver pass; may set *stop to end this robot's loop.
  virtual void EachIteration(double now, Agent& agent, std::atomic<bool>* stop) = 0;
  /// The loop ended.
  virtual void EndLoop(const AgentLoopResult& loop) = 0;
  /// A time of the loop transport's clock on the team's clock (common to every robot).
  virtual double TeamTime(double local) const = 0;
  /// Hands `mine` over. Robot 0 gets the whole team's records when they all arrived; every other
  /// robot, and robot 0 without a complete set, gets nullopt.
  virtual std::optional<TeamFinal> Gather(const RobotFinal& mine) = 0;
  /// A stop was requested (Ctrl-C): a start-up step that gave up then reports kInterrupted.
  virtual bool Interrupted() const = 0;
  /// --verify (engine/process_verify.h), after EndLoop, every robot at once: the link the team's
  /// certificate runs on; null when this executor cannot verify yet.
  virtual std::unique_ptr<CertificateLink> OpenCertificateLink(const Agent& /*agent*/) { return nullptr; }
  /// A team-wide sample taken in rounds (--refine on mpi: cost and gradnorm are team sums every
  /// robot knows, no poses travel): robot 0 adds it to the trace and the progress lines, at most
  /// once per trace period, timed and counted by the executor. Every robot may call it.
  virtual void RoundSample(const SolveProgress& /*sample*/) {}
  /// Whether the end of a run lives in the loop (lcm: done statuses, the trace snapshots robot 0
  /// judges gathered final sets by), so that a team the rounds converged still runs a closing loop.
  virtual bool ClosesInLoop() const { return false; }
};

/// Relative rise over the team's last evaluated snapshot cost above which robot 0 refuses a
/// gathered final set or estimate as forged or corrupted (the robots only descend from there).
constexpr double kGatheredCostTolerance = 0.01;

/// What robot 0 needs to evaluate the team's estimate (the whole graph).
struct TeamEvaluation {
  const PoseGraph* graph = nullptr;
  const Partition* partition = nullptr;
  const LiftedProblem* problem = nullptr;
};

/// One robot's process-mode run.
struct ProcessRobotRun {
  /// This robot's run (step, init, termination, seconds, robots = {its report}); on robot 0 with
  /// a TeamFinal and an evaluation, the whole team's (team_result).
  SolveResult result;
  Matrix X_a;                ///< Its lifted poses at the end (empty if it never initialised).
  bool team_result = false;
};

/// Runs robot `robot` of `options.robots` through the lifecycle (see file comment). `own_graph`
/// is the graph `view` was cut from (its ids name the poses); `warm_start` in its order, or null.
/// `evaluation` (robot 0, may be null) turns a gathered team into the team's result.
ProcessRobotRun RunProcessRobot(TeamCollectives& team, const RobotView& view, const PoseGraph& own_graph, int robot,
                                const SolveOptions& options, const Poses* warm_start, const TeamEvaluation* evaluation);

/// Robot 0: the SolveResult of a gathered team (FinishResult of the assembled iterate; seconds
/// from the team-clock times: init until the last robot was ready, optimise until the last
/// ended). Keeps result->step and the other fields of the own run. A robust run (`robust`
/// enabled) takes each edge's weight from its owner's report (FinishRobustResult) and counts the
/// shared edges whose other end reported a different weight.
void AssembleTeamResult(const TeamEvaluation& evaluation, const TeamFinal& team, const RobustOptions& robust,
                        SolveResult* result);

/// The team's termination from the robots': failed, then interrupted, win; converged only if all
/// converged; else time limit, then iteration limit.
TerminationReason CombineTerminations(const std::vector<TerminationReason>& terminations);

}  // namespace asapp

#endif  // ASAPP_ENGINE_PROCESS_TEAM_H_
