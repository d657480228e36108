/// \file
/// RobotDriver: what one robot does, and when, on any clock. Every executor drives its robots
/// through it: the real-time loop (RunAgentLoop: a thread of `threads`, an MPI rank, an LCM
/// process) calls Advance(now) and sleeps until the time it returns; the `sim` executor schedules
/// each robot's wake-ups as events of its virtual-time queue. Advance does what is due at `now`:
///
///   stop requested, or (process mode) the time limit passed: finish
///   Poll (messages -> cache, statuses)
///   not aligned yet: InitStep (spanning tree: join the team frame through a shared closure;
///     chordal: a Jacobi step when a neighbour's values changed), publishing new values at once
///   publish separators when due: every comm_period (0 = after every update), the periodic
///     timer starting at a random phase once the robot is ready; while the robot is aligned but
///     not ready, every init_publish_period so late or lossy peers still get them
///   publish status when due (runs the distributed termination test)
///   ready, not finished, and the Poisson clock ticked (rate 0: always): Update. At rate 0 a
///     robot about to repeat an update on unchanged neighbour values waits idle_sleep once first.
///
/// --straggle F makes the robot F times slower: its clock runs at rate / F, or without a clock it
/// idles (F - 1) times the duration of each update after it (an update takes no virtual time, so
/// a straggler in `sim`, which always has a clock, is slowed through its rate).
///
/// Process mode (own_stop = true) ends by itself: when the team converged (after lingering
/// `linger` seconds so peers hear the done flag), at max_updates, or at time_limit (counted from
/// the first Advance, so it bounds a robot that never joins). In team mode (own_stop = false: the
/// threads and sim executors, whose caller watches the whole team) only hooks.stop ends it, and a
/// robot that finished keeps publishing until then.
#ifndef ASAPP_ENGINE_ROBOT_DRIVER_H_
#define ASAPP_ENGINE_ROBOT_DRIVER_H_

#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <random>
#include <string>

#include "asapp/agent/agent.h"
#include "asapp/engine/solve_options.h"
#include "asapp/engine/solve_result.h"
#include "asapp/transport/transport.h"

namespace asapp {

/// Options of a robot's schedule; LoopOptionsFrom fills them from a solve's options.
struct AgentLoopOptions {
  double rate_hz = 1000.0;            ///< Poisson clock rate; 0 = as fast as possible.
  double comm_period = 0.0;           ///< Seconds between separator publications; 0 = after every update.
  double status_period = 0.02;        ///< Seconds between status records.
  double init_publish_period = 0.05;  ///< Aligned but not ready: re-publish separators this often.
  double time_limit = 60.0;           ///< Process mode: seconds from the first Advance.
  std::uint64_t max_updates = 0;      ///< Stop updating after this many (0 = no limit).
  std::uint64_t seed = 1;             ///< Poisson clock and publication phase seed (mixed with the robot id).
  double straggle = 1.0;              ///< >= 1: slow-down factor of this robot (see file comment).
  bool own_stop = true;               ///< Process mode (see file comment).
  double linger = 0.25;               ///< Process mode: seconds of status after done.
  /// Rate 0: before an update that would read neighbour values this robot already made this
  /// many updates on (0 = never), wait idle_sleep once, then update anyway, news or not. With
  /// more robots than cores a robot would otherwise spend its whole time slice solving its own
  /// subproblem against the same stale values while the descheduled neighbours cannot move;
  /// waiting hands the core to them (docs/DEFAULTS.md "The rate").
  int idle_after_same_values = 1;
  double idle_sleep = 100e-6;  ///< Seconds (see idle_after_same_values; also the initialising poll).
  double finished_poll = 1e-3;  ///< Seconds between passes of a robot that is done or at max_updates.
  /// Process mode: end once the whole team is ready (Agent::team_ready) and has been for `linger`
  /// seconds, so that every peer hears this robot's ready status before it goes (the meeting
  /// point of a refinement in rounds after the in-loop initialisation; AgentLoopResult::team_ready).
  bool stop_when_team_ready = false;
};
/// Robot `robot`'s options (its --straggle factor included).
AgentLoopOptions LoopOptionsFrom(const SolveOptions& options, int robot, bool own_stop);

/// What the caller may plug in.
struct AgentLoopHooks {
  const std::atomic<bool>* stop = nullptr;             ///< Ends the robot's run when set (interrupt, monitor).
  std::atomic<std::uint64_t>* team_updates = nullptr;  ///< In-process: team update counter (staleness in updates).
  std::function<void(double now)> each_iteration;      ///< Called once per Advance (e.g. snapshot windows).
};

/// How the run ended (times on the transport's clock).
struct AgentLoopResult {
  TerminationReason termination = TerminationReason::kTimeLimit;
  std::string message;  ///< Why, when it failed (e.g. never joined the team frame).
  double start_time = 0.0;
  std::optional<double> ready_time;         ///< First ready() (end of initialisation).
  std::optional<double> first_update_time;  ///< First Update.
  double end_time = 0.0;
  bool team_ready = false;  ///< Ended by stop_when_team_ready (termination is then meaningless).
};

/// See file comment. The agent must be Initialize()d; agent and transport outlive the driver.
class RobotDriver {
 public:
  RobotDriver(Agent& agent, Transport& transport, const AgentLoopOptions& options, const AgentLoopHooks& hooks = {});

  /// Does what is due at `now` (the transport's clock) and returns when to call again: a time
  /// <= now means at once, +infinity that the run finished.
  double Advance(double now);

  bool finished() const { return finished_; }
  const AgentLoopResult& result() const { return result_; }

 private:
  void Finish(TerminationReason reason, double now);
  /// Publications, status, the each-iteration hook; true when the agent is ready.
  bool Communicate(double now);
  /// The earliest of the periodic publication and status times, and of the clock tick if asked.
  double NextDue(bool with_tick) const;
  std::uint64_t TeamCount() const;

  Agent& agent_;
  Transport& transport_;
  AgentLoopOptions o_;
  AgentLoopHooks hooks_;
  double rate_;  // the robot's clock rate (straggle applied); 0 = none
  std::mt19937_64 rng_;
  std::exponential_distribution<double> interval_;
  AgentLoopResult result_;
  bool started_ = false;
  bool finished_ = false;
  bool waited_ = false;  // the idle rule already waited once before the next update
  double start_ = 0.0, next_publish_ = 0.0, next_status_ = 0.0, next_tick_ = 0.0;
  std::optional<double> done_since_;
  std::optional<double> team_ready_since_;  // stop_when_team_ready: first pass it held
};

}  // namespace asapp

#endif  // ASAPP_ENGINE_ROBOT_DRIVER_H_
