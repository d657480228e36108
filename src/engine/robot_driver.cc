#include "asapp/engine/robot_driver.h"

#include <algorithm>
#include <cmath>

namespace asapp {

namespace {

constexpr double kNever = std::numeric_limits<double>::infinity();

/// The robot's generator, from the solve's seed and the robot id through a seed sequence: nearby
/// integer seeds give correlated first draws, and robots whose publication phases nearly
/// coincide behave like Jacobi rounds (docs/DESIGN.md "Randomness").
std::mt19937_64 RobotGenerator(std::uint64_t seed, int robot) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(robot), 0x5eed5u};
  return std::mt19937_64(seq);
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

RobotDriver::RobotDriver(Agent& agent, Transport& transport, const AgentLoopOptions& options, const AgentLoopHooks& hooks)
    : agent_(agent),
      transport_(transport),
      o_(options),
      hooks_(hooks),
      rate_(options.rate_hz / std::max(1.0, options.straggle)),
      rng_(RobotGenerator(options.seed, agent.robot())),
      interval_(rate_ > 0.0 ? rate_ : 1.0) {}

std::uint64_t RobotDriver::TeamCount() const {
  return hooks_.team_updates ? hooks_.team_updates->load(std::memory_order_relaxed) : 0;
}

void RobotDriver::Finish(TerminationReason reason, double now) {
  result_.termination = reason;
  result_.end_time = now;
  finished_ = true;
}

bool RobotDriver::Communicate(double now) {
  const bool ready = agent_.ready();
  if (ready && !result_.ready_time) {
    result_.ready_time = now;
    // The periodic timer starts at a random phase, as robots with their own timers would: robots
    // that start together and publish in lockstep behave like synchronous Jacobi rounds (every
    // robot moves on the same stale snapshot), which is slower and can oscillate.
    if (o_.comm_period > 0.0) {
      agent_.PublishSeparators(transport_, now, TeamCount());
      next_publish_ = now + std::uniform_real_distribution<double>(0.0, o_.comm_period)(rng_);
    }
  }
  const double period = ready ? o_.comm_period : std::max(o_.comm_period, o_.init_publish_period);
  if ((period > 0.0 || !ready) && now >= next_publish_) {
    agent_.PublishSeparators(transport_, now, TeamCount());
    next_publish_ = std::max(next_publish_ + period, now);
  }
  if (now >= next_status_) {
    agent_.PublishStatus(transport_, now);
    next_status_ = now + o_.status_period;
  }
  if (hooks_.each_iteration) hooks_.each_iteration(now);
  return ready;
}

double RobotDriver::NextDue(bool with_tick) const {
  double due = next_status_;
  if (o_.comm_period > 0.0) due = std::min(due, next_publish_);
  if (with_tick && rate_ > 0.0) due = std::min(due, next_tick_);
  return due;
}

double RobotDriver::Advance(double now) {
  if (finished_) return kNever;
  if (!started_) {
    started_ = true;
    start_ = now;
    result_.start_time = now;
    next_publish_ = next_status_ = next_tick_ = now;
  }
  if (hooks_.stop != nullptr && hooks_.stop->load(std::memory_order_relaxed)) {
    Finish(TerminationReason::kInterrupted, now);
    return kNever;
  }
  if (o_.own_stop && now - start_ >= o_.time_limit) {
    Finish(TerminationReason::kTimeLimit, now);
    if (!agent_.ready()) {
      result_.termination = TerminationReason::kFailed;
      result_.message = "robot " + std::to_string(agent_.robot()) + " never " +
                        (agent_.aligned() ? "received every neighbour's separators" : "joined the team frame") +
                        " within the time limit";
    }
    return kNever;
  }
  transport_.Poll(agent_);
  // Initialisation (spanning-tree alignment or a chordal Jacobi step); new values go out at once.
  bool init_stepped = false;
  if (!agent_.aligned() && agent_.InitStep(now)) {
    init_stepped = true;
    agent_.PublishSeparators(transport_, now, TeamCount());
    next_publish_ = now + std::max(o_.comm_period, o_.init_publish_period);
  }
  const bool ready = Communicate(now);
  if (o_.own_stop && o_.stop_when_team_ready && ready && agent_.team_ready()) {
    if (!team_ready_since_) team_ready_since_ = now;
    if (now - *team_ready_since_ >= o_.linger) {
      Finish(TerminationReason::kConverged, now);
      result_.team_ready = true;
      return kNever;
    }
    return std::min(now + o_.finished_poll, NextDue(/*with_tick=*/false));  // no updates meanwhile
  }

  const bool limit = o_.max_updates > 0 && agent_.updates() >= o_.max_updates;
  if (!ready && !limit && !agent_.done()) {
    // The next initialisation step waits for the neighbours' new values: poll again soon (a
    // pass that stepped goes on at once).
    return init_stepped ? now : now + o_.idle_sleep;
  }
  if (agent_.done() || limit) {
    if (o_.own_stop) {
      if (!done_since_) done_since_ = now;
      if (now - *done_since_ >= o_.linger) {
        Finish(agent_.done() ? TerminationReason::kConverged : TerminationReason::kIterationLimit, now);
        return kNever;
      }
    }
    return std::min(now + o_.finished_poll, NextDue(/*with_tick=*/false));
  }
  if (rate_ > 0.0 && now < next_tick_) return NextDue(/*with_tick=*/true);
  if (rate_ == 0.0 && o_.idle_after_same_values > 0 && !waited_ &&
      agent_.updates_on_current_values() >= o_.idle_after_same_values) {
    waited_ = true;
    return now + o_.idle_sleep;
  }
  waited_ = false;
  if (!result_.first_update_time) result_.first_update_time = now;
  const std::uint64_t stamp = hooks_.team_updates ? hooks_.team_updates->fetch_add(1, std::memory_order_relaxed) + 1 : 0;
  agent_.Update(now, stamp);
  const double after = transport_.Now();
  if (o_.comm_period == 0.0) agent_.PublishSeparators(transport_, after, TeamCount());
  if (rate_ > 0.0) {
    next_tick_ = std::max(next_tick_, now - 1.0 / rate_) + interval_(rng_);
    return NextDue(/*with_tick=*/true);
  }
  return o_.straggle > 1.0 ? after + (o_.straggle - 1.0) * (after - now) : after;
}

}  // namespace asapp
