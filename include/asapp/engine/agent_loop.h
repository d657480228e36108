/// \file
/// RunAgentLoop: one robot's life on any Transport, the loop every concurrent executor runs
/// (a thread of `threads`, an MPI rank, an LCM process). It never waits for a peer:
///
///   repeat until stopped:
///     Poll (messages -> cache, statuses)
///     not aligned yet: InitStep (spanning tree: join the team frame through a shared closure;
///       chordal: a Jacobi step when a neighbour's values changed), publishing new values at once
///     publish separators when due: every comm_period (0 = after every update); while the robot
///       is aligned but not ready, every init_publish_period so late or lossy peers still get them
///     publish status when due (runs the distributed termination test)
///     ready and not finished: Update on the Poisson clock (rate 0 = as fast as possible, but
///       a robot about to repeat an update on unchanged neighbour values sleeps idle_sleep first);
///       --straggle F makes the robot F times slower: its clock runs at rate / F, or, without a
///       clock, it idles (F - 1) times the duration of each pass (poll, publish, update) after it
///
/// A loop in process mode (own_stop = true) ends by itself: when the team converged (after
/// lingering `linger` seconds so peers hear the done flag), at max_updates, or at time_limit
/// (counted from the loop's start, so it bounds a robot that never joins). In team mode
/// (own_stop = false, the threads executor) only hooks.stop ends it; a robot that finished keeps
/// answering with publications until then.
#ifndef ASAPP_ENGINE_AGENT_LOOP_H_
#define ASAPP_ENGINE_AGENT_LOOP_H_

#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>

#include "asapp/agent/agent.h"
#include "asapp/engine/solve_options.h"
#include "asapp/engine/solve_result.h"
#include "asapp/transport/transport.h"

namespace asapp {

/// Options of RunAgentLoop; LoopOptionsFrom fills them from a solve's options.
struct AgentLoopOptions {
  double rate_hz = 1000.0;            ///< Poisson clock rate; 0 = as fast as possible.
  double comm_period = 0.0;           ///< Seconds between separator publications; 0 = after every update.
  double status_period = 0.02;        ///< Seconds between status records.
  double init_publish_period = 0.05;  ///< Aligned but not ready: re-publish separators this often.
  double time_limit = 60.0;           ///< Process mode: seconds from the loop's start.
  std::uint64_t max_updates = 0;      ///< Stop updating after this many (0 = no limit).
  std::uint64_t seed = 1;             ///< Poisson clock seed (mixed with the robot id).
  double straggle = 1.0;              ///< >= 1: slow-down factor of this robot (see file comment).
  bool own_stop = true;               ///< Process mode (see file comment).
  double linger = 0.25;               ///< Process mode: seconds of status after done.
  /// Rate 0: before an update that would read neighbour values this robot already made this
  /// many updates on (0 = never), sleep idle_sleep once, then update anyway, news or not. With
  /// more robots than cores a robot would otherwise spend its whole time slice (milliseconds,
  /// ~100 updates) solving its own subproblem against the same stale neighbour values while the
  /// descheduled neighbours cannot move; sleeping hands the core to them, and a robot whose
  /// neighbours fell silent still optimises (one update per idle_sleep). Waits for nobody.
  /// asapp_speed_bench (5 threads, 2 cores, CSAIL to gradnorm 1e-2, median of 5): 1 -> 1.08 s,
  /// 2 -> 1.76 s, sched_yield instead of a sleep 2.7 s.
  int idle_after_same_values = 1;
  double idle_sleep = 100e-6;  ///< Seconds (see idle_after_same_values).
};
/// Robot `robot`'s loop options (its --straggle factor included).
AgentLoopOptions LoopOptionsFrom(const SolveOptions& options, int robot, bool own_stop);

/// What the caller may plug in.
struct AgentLoopHooks {
  const std::atomic<bool>* stop = nullptr;             ///< Ends the loop when set (interrupt, monitor).
  std::atomic<std::uint64_t>* team_updates = nullptr;  ///< In-process: team update counter (staleness in updates).
  std::function<void(double now)> each_iteration;      ///< Called once per loop pass (e.g. snapshot windows).
};

/// How the loop ended (times on the transport's clock).
struct AgentLoopResult {
  TerminationReason termination = TerminationReason::kTimeLimit;
  std::string message;  ///< Why, when it failed (e.g. never joined the team frame).
  double start_time = 0.0;
  double ready_time = std::numeric_limits<double>::quiet_NaN();         ///< First ready() (end of init).
  double first_update_time = std::numeric_limits<double>::quiet_NaN();
  double end_time = 0.0;
};

/// See file comment. The agent must be Initialize()d.
AgentLoopResult RunAgentLoop(Agent& agent, Transport& transport, const AgentLoopOptions& options,
                             const AgentLoopHooks& hooks = {});

}  // namespace asapp

#endif  // ASAPP_ENGINE_AGENT_LOOP_H_
