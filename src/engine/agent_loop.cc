#include "asapp/engine/agent_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <thread>

namespace asapp {
namespace {

void SleepFor(double seconds) {
  if (seconds > 0.0) std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
}


}  // namespace

AgentLoopOptions LoopOptionsFrom(const SolveOptions& o, int robot, bool own_stop) {
  AgentLoopOptions l;
  l.rate_hz = o.Rate();
  l.comm_period = o.comm_period;
  l.status_period = o.status_period;
  l.time_limit = o.time_limit;
  l.max_updates = o.max_updates;
  l.seed = o.seed;
  l.own_stop = own_stop;
  if (robot == o.straggle_robot) l.straggle = o.straggle_factor;
  return l;
}

AgentLoopResult RunAgentLoop(Agent& agent, Transport& transport, const AgentLoopOptions& o, const AgentLoopHooks& hooks) {
  AgentLoopResult result;
  std::mt19937_64 rng(o.seed * 1000003ULL + static_cast<std::uint64_t>(agent.robot()));
  // A straggler's clock runs F times slower; without a clock it idles (F - 1) x each pass's time.
  const double rate = o.rate_hz / std::max(1.0, o.straggle);
  std::exponential_distribution<double> interval(rate > 0.0 ? rate : 1.0);
  const double start = transport.Now();
  result.start_time = start;
  double next_publish = start, next_status = start, next_tick = start;
  double done_since = std::numeric_limits<double>::quiet_NaN();
  bool slept = false;
  auto team_count = [&] { return hooks.team_updates ? hooks.team_updates->load(std::memory_order_relaxed) : 0; };

  for (;;) {
    if (hooks.stop != nullptr && hooks.stop->load(std::memory_order_relaxed)) {
      result.termination = TerminationReason::kInterrupted;
      break;
    }
    const double now = transport.Now();
    if (o.own_stop && now - start >= o.time_limit) {
      result.termination = TerminationReason::kTimeLimit;
      if (!agent.ready()) {
        result.termination = TerminationReason::kFailed;
        result.message = "robot " + std::to_string(agent.robot()) + " never " +
                         (agent.aligned() ? "received every neighbour's separators" : "joined the team frame") +
                         " within the time limit";
      }
      break;
    }
    transport.Poll(agent);
    // Initialisation (spanning-tree alignment or a chordal Jacobi step); new values go out at once.
    bool init_stepped = false;
    if (!agent.aligned() && agent.InitStep(now)) {
      init_stepped = true;
      agent.PublishSeparators(transport, now, team_count());
      next_publish = now + std::max(o.comm_period, o.init_publish_period);
    }
    const bool ready = agent.ready();
    if (ready && std::isnan(result.ready_time)) {
      result.ready_time = now;
      // Periodic publication starts at a random phase, as robots with their own timers would:
      // robots that start together and publish in lockstep behave like synchronous Jacobi rounds
      // (every robot moves on the same stale snapshot), which is slower and can oscillate.
      if (o.comm_period > 0.0) {
        agent.PublishSeparators(transport, now, team_count());
        next_publish = now + std::uniform_real_distribution<double>(0.0, o.comm_period)(rng);
      }
    }
    const double period = ready ? o.comm_period : std::max(o.comm_period, o.init_publish_period);
    if ((period > 0.0 || !ready) && now >= next_publish) {
      agent.PublishSeparators(transport, now, team_count());
      next_publish = std::max(next_publish + period, now);
    }
    if (now >= next_status) {
      agent.PublishStatus(transport, now);
      next_status = now + o.status_period;
    }
    if (hooks.each_iteration) hooks.each_iteration(now);

    const bool limit = o.max_updates > 0 && agent.updates() >= o.max_updates;
    if (agent.done() || limit || !ready) {
      if (o.own_stop && (agent.done() || limit)) {
        if (std::isnan(done_since)) done_since = now;
        if (now - done_since >= o.linger) {
          result.termination = agent.done() ? TerminationReason::kConverged : TerminationReason::kIterationLimit;
          break;
        }
      }
      // Initialising: the next step waits for the neighbours' new values, so poll again soon
      // (a 1 ms pause per pass made each chordal Jacobi round cost ~1 ms: CSAIL over 5 MPI ranks
      // spent 4.5 s in 4,000 rounds); a pass that stepped goes on at once.
      if (!ready && !agent.done() && !limit) {
        if (!init_stepped) SleepFor(o.idle_sleep);
        continue;
      }
      SleepFor(0.001);
      continue;
    }
    if (o.rate_hz == 0.0 && o.idle_after_same_values > 0 && !slept &&
        agent.updates_on_current_values() >= o.idle_after_same_values) {
      SleepFor(o.idle_sleep);
      slept = true;
      continue;
    }
    slept = false;
    if (std::isnan(result.first_update_time)) result.first_update_time = now;
    const std::uint64_t stamp = hooks.team_updates ? hooks.team_updates->fetch_add(1, std::memory_order_relaxed) + 1 : 0;
    agent.Update(now, stamp);
    const double after = transport.Now();
    if (o.comm_period == 0.0) agent.PublishSeparators(transport, after, team_count());
    if (o.straggle > 1.0 && o.rate_hz == 0.0) SleepFor((o.straggle - 1.0) * (transport.Now() - now));
    if (rate > 0.0) {
      next_tick = std::max(next_tick, now - 1.0 / rate) + interval(rng);
      SleepFor(next_tick - transport.Now());
    }
  }
  result.end_time = transport.Now();
  return result;
}

}  // namespace asapp
