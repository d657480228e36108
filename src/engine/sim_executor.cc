// The `sim` executor: a discrete-event run of the team in virtual time (see executors.h). Each
// robot is a RobotDriver (the same schedule the real-time loop runs) whose wake-ups are events;
// messages become delivery events `latency` later. Updates take no virtual time.
#include <memory>
#include <algorithm>
#include <atomic>
#include <limits>
#include <queue>
#include <random>

#include "engine/executors_internal.h"
#include "asapp/engine/robot_driver.h"
#include "engine/team_refine.h"

namespace asapp {
namespace {

enum class EventKind { kWake, kDeliverSeparators, kDeliverStatus, kTrace };

struct Event {
  double time = 0.0;
  std::uint64_t order = 0;  // creation order: breaks ties deterministically
  EventKind kind = EventKind::kWake;
  int robot = 0;
  std::shared_ptr<const SeparatorMessage> separators;
  std::shared_ptr<const StatusMessage> status;
};

struct Later {
  bool operator()(const Event& a, const Event& b) const {
    return a.time != b.time ? a.time > b.time : a.order > b.order;
  }
};

/// The event queue plus the endpoints that turn publications into delivery events.
class SimWorld {
 public:
  SimWorld(std::vector<std::vector<int>> neighbours, double latency, double drop_rate, std::uint64_t seed)
      : neighbours_(std::move(neighbours)), latency_(latency), drop_rate_(drop_rate), rng_(seed) {}

  /// --drop-rate: whether one delivery is lost.
  bool Lost() { return drop_rate_ > 0.0 && std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < drop_rate_; }

  void Push(Event e) {
    e.order = next_order_++;
    queue_.push(std::move(e));
  }
  bool Empty() const { return queue_.empty(); }
  Event Pop() {
    Event e = queue_.top();
    queue_.pop();
    return e;
  }
  double now = 0.0;

  class Endpoint : public Transport {
   public:
    Endpoint(SimWorld* world, int robot) : world_(world), robot_(robot) {}
    void PublishSeparators(const SeparatorMessage& m) override {
      auto shared = std::make_shared<const SeparatorMessage>(m);
      for (int to : world_->neighbours_[static_cast<std::size_t>(robot_)]) {
        if (world_->Lost()) continue;
        Event e;
        e.time = world_->now + world_->latency_;
        e.kind = EventKind::kDeliverSeparators;
        e.robot = to;
        e.separators = shared;
        world_->Push(std::move(e));
      }
    }
    void PublishStatus(const StatusMessage& s) override {
      auto shared = std::make_shared<const StatusMessage>(s);
      for (int to = 0; to < static_cast<int>(world_->neighbours_.size()); ++to) {
        if (to == robot_ || world_->Lost()) continue;
        Event e;
        e.time = world_->now + world_->latency_;
        e.kind = EventKind::kDeliverStatus;
        e.robot = to;
        e.status = shared;
        world_->Push(std::move(e));
      }
    }
    void Poll(MessageHandler&) override {}  // deliveries are events
    double Now() const override { return world_->now; }

   private:
    SimWorld* world_;
    int robot_;
  };

 private:
  std::vector<std::vector<int>> neighbours_;
  double latency_;
  double drop_rate_;
  std::mt19937_64 rng_;
  std::uint64_t next_order_ = 0;
  std::priority_queue<Event, std::vector<Event>, Later> queue_;
};

}  // namespace

void RunSimulated(Team& team, const SolveOptions& options, const ProgressCallback& progress,
                  const std::atomic<bool>* interrupt, SolveResult* result) {
  const int n = team.size();
  SimWorld world(team.NeighbourLists(), options.latency, options.drop_rate, options.seed * 7919ULL);
  std::atomic<std::uint64_t> updates{0};
  AgentLoopHooks hooks;
  hooks.team_updates = &updates;
  // --refine rtr: the team's rounds first, each exchange costing RoundSeconds of virtual time.
  const WallTimer wall;
  double t0 = 0.0;
  if (options.RefineInRounds()) {
    const double round = RoundSeconds(options);
    const auto refined = RefineInRounds(
        team, options, [round](std::uint64_t exchanges) { return round * static_cast<double>(exchanges); }, progress,
        interrupt, result);
    t0 = round * static_cast<double>(result->refine.exchanges + 1);  // + the closing exchange
    if (RoundsEndTheRun(refined, options)) {
      result->termination = *refined;
      result->seconds_optimize = std::min(t0, options.time_limit);
      result->wall_seconds_optimize = wall.Seconds();
      result->trace.push_back(team.Evaluate(team.Snapshot(), result->seconds_optimize, 0));
      return;
    }
  }
  std::vector<std::unique_ptr<Transport>> endpoints;
  std::vector<std::unique_ptr<RobotDriver>> drivers;
  for (int a = 0; a < n; ++a) {
    endpoints.push_back(std::make_unique<SimWorld::Endpoint>(&world, a));
    drivers.push_back(std::make_unique<RobotDriver>(team.agent(a), *endpoints.back(),
                                                    LoopOptionsFrom(options, a, /*own_stop=*/false), hooks));
    world.Push(Event{t0, 0, EventKind::kWake, a, nullptr, nullptr});
  }
  world.Push(Event{t0, 0, EventKind::kTrace, 0, nullptr, nullptr});
  world.now = t0;

  double next_progress = t0;
  result->termination = TerminationReason::kTimeLimit;
  while (!world.Empty()) {
    Event e = world.Pop();
    if (e.time > options.time_limit) break;
    world.now = e.time;
    Agent& agent = team.agent(e.robot);
    switch (e.kind) {
      case EventKind::kWake: {
        const double wake = drivers[static_cast<std::size_t>(e.robot)]->Advance(world.now);
        // Virtual time must move on: a wake-up "at once" (which needs a clock-less robot, and
        // sim always has a clock) goes after every event already queued for this instant.
        if (wake < std::numeric_limits<double>::infinity())
          world.Push(Event{std::max(wake, world.now), 0, EventKind::kWake, e.robot, nullptr, nullptr});
        break;
      }
      case EventKind::kDeliverSeparators:
        agent.OnSeparators(*e.separators);
        break;
      case EventKind::kDeliverStatus:
        agent.OnStatus(*e.status);
        break;
      case EventKind::kTrace: {
        const TraceSample s = team.Evaluate(team.Snapshot(), world.now, updates.load());
        result->trace.push_back(s);
        if (progress && options.progress_period > 0.0 && world.now >= next_progress) {
          progress(MakeProgress(team, s));
          next_progress = world.now + options.progress_period;
        }
        world.Push(Event{world.now + options.trace_period, 0, EventKind::kTrace, 0, nullptr, nullptr});
        break;
      }
    }
    if (const auto stop_reason = StopReason(team, options, interrupt)) {
      result->termination = *stop_reason;
      break;
    }
  }
  const double end = std::min(world.now, options.time_limit);
  result->seconds_optimize = end;
  result->wall_seconds_optimize = wall.Seconds();
  const Matrix X = team.Snapshot();
  if (result->trace.empty() || result->trace.back().time_s < end)
    result->trace.push_back(team.Evaluate(X, end, updates.load()));
}

}  // namespace asapp
