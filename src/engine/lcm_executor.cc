// The `lcm` executor: one robot per process over LCM (see include/asapp/engine/lcm_executor.h).
#include "asapp/engine/lcm_executor.h"

#include <optional>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <sstream>
#include <thread>

#include "asapp/agent/step_size.h"
#include "asapp/common/errors.h"
#include "asapp/common/logging.h"
#include "asapp/engine/agent_loop.h"
#include "asapp/engine/agent_setup.h"
#include "asapp/geometry/lifted.h"
#include "asapp/geometry/rounding.h"
#include "asapp/graph/robot_graph.h"
#include "asapp/problem/lifted_problem.h"
#include "asapp/transport/fault_injection.h"
#include "asapp/transport/id_translation.h"

namespace asapp {
namespace {

void Sleep(double seconds) { std::this_thread::sleep_for(std::chrono::duration<double>(std::max(0.0, seconds))); }

bool Interrupted(const std::atomic<bool>* interrupt) { return interrupt != nullptr && interrupt->load(); }

std::string Prefix(int robot) { return "[lcm robot " + std::to_string(robot) + "] "; }

/// Everything the process knows of the team's layout.
struct Layout {
  RobotView view;
  bool full_graph = false;
  Partition partition;  // full graph only
  TeamStepFacts facts;
};

Layout MakeLayout(const PoseGraph& graph, const SolveOptions& o) {
  Layout l;
  if (!o.robot_graph.empty()) {
    l.view = MakeViewFromRobotGraph(graph, o.robot, o.robots);
    // Only our own part is known: a conservative sparsity (every robot a neighbour of all).
    l.facts.robots = o.robots;
    l.facts.rho = 1.0;
    l.facts.gershgorin_bound = LocalGershgorinBound(l.view);
    return l;
  }
  l.full_graph = true;
  l.partition = PartitionGraph(graph, graph.HasSymbolKeys() ? 0 : o.robots);
  if (l.partition.num_robots != o.robots)
    throw InvalidInput("expected --robots " + std::to_string(l.partition.num_robots) +
                       " (the graph's symbol keys name that many robots), found '" + std::to_string(o.robots) + "'");
  std::vector<RobotView> views;
  for (int a = 0; a < o.robots; ++a) views.push_back(MakeRobotView(graph, l.partition, a));
  l.facts = ComputeTeamStepFacts(views);
  l.view = views[static_cast<std::size_t>(o.robot)];
  return l;
}


LcmRobotSummary SummaryOf(const RobotReport& r, double seconds_optimize, TerminationReason t) {
  LcmRobotSummary s;
  s.updates = r.updates;
  s.messages_sent = r.messages_sent;
  s.messages_received = r.messages_received;
  s.messages_rejected = r.messages_rejected;
  s.bytes_sent = r.bytes_sent;
  s.bytes_received = r.bytes_received;
  s.init_messages_sent = r.init_messages_sent;
  s.staleness_updates_median = r.staleness_updates_median;
  s.staleness_updates_p99 = r.staleness_updates_p99;
  s.staleness_s_median = r.staleness_s_median;
  s.staleness_s_p99 = r.staleness_s_p99;
  s.local_gradnorm = r.final_local_gradnorm;
  s.seconds_optimize = seconds_optimize;
  s.termination = static_cast<int>(t);
  return s;
}

RobotReport ReportOf(const LcmRobotSummary& s) {
  RobotReport r;
  r.updates = s.updates;
  r.messages_sent = s.messages_sent;
  r.messages_received = s.messages_received;
  r.messages_rejected = s.messages_rejected;
  r.bytes_sent = s.bytes_sent;
  r.bytes_received = s.bytes_received;
  r.init_messages_sent = s.init_messages_sent;
  r.staleness_updates_median = s.staleness_updates_median;
  r.staleness_updates_p99 = s.staleness_updates_p99;
  r.staleness_s_median = s.staleness_s_median;
  r.staleness_s_p99 = s.staleness_s_p99;
  r.final_local_gradnorm = s.local_gradnorm;
  return r;
}

/// Robot 0's assembly of the team's lifted iterate from pose sets (own one included).
class TeamAssembly {
 public:
  TeamAssembly(const PoseGraph& graph, int robots, int r)
      : graph_(graph), X_(Matrix::Zero(r, (graph.dim() + 1) * static_cast<Index>(graph.num_poses()))),
        have_(graph.num_poses(), false), sets_(static_cast<std::size_t>(robots)) {}

  /// Takes a set; false (and nothing written) when it names a pose the graph lacks.
  bool Add(const LcmPoseSet& s) {
    const Index b = graph_.dim() + 1;
    std::vector<long> index;
    for (std::uint64_t id : s.pose_ids) {
      index.push_back(graph_.IndexOf(id));
      if (index.back() < 0) return false;
    }
    for (std::size_t k = 0; k < index.size(); ++k) {
      X_.middleCols(static_cast<Index>(index[k]) * b, b) = s.values.middleCols(static_cast<Index>(k) * b, b);
      have_[static_cast<std::size_t>(index[k])] = true;
    }
    sets_[static_cast<std::size_t>(s.robot)] = s;
    return true;
  }
  bool Complete() const { return std::all_of(have_.begin(), have_.end(), [](bool h) { return h; }); }
  bool Has(int robot) const { return sets_[static_cast<std::size_t>(robot)].has_value(); }
  const std::optional<LcmPoseSet>& set(int robot) const { return sets_[static_cast<std::size_t>(robot)]; }
  const Matrix& X() const { return X_; }

 private:
  const PoseGraph& graph_;
  Matrix X_;
  std::vector<bool> have_;
  std::vector<std::optional<LcmPoseSet>> sets_;
};

double SystemNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

LcmPoseSet OwnPoseSet(const PoseGraph& graph, const RobotView& view, const Matrix& X_a, bool final, std::uint64_t seq) {
  LcmPoseSet s;
  s.robot = view.robot;
  s.final = final;
  s.sequence = seq;
  for (std::size_t p : view.own_poses) s.pose_ids.push_back(graph.id(p));
  s.values = X_a;
  return s;
}

}  // namespace

bool LcmRunOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& e) {
    if (error) *error = e;
    return false;
  };
  if (!(drop_rate >= 0.0 && drop_rate < 1.0))
    return fail("expected --drop-rate in [0, 1), found '" + std::to_string(drop_rate) + "'");
  if (team.empty() || team.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") != std::string::npos)
    return fail("expected --team made of letters, digits, '_' or '-', found '" + team + "'");
  if (!(hello_period > 0.0 && team_period > 0.0 && anchor_wait >= 0.0 && gather_timeout >= 0.0 && final_linger >= 0.0))
    return fail("LCM periods and timeouts must be positive");
  if (!(min_publish_interval >= 0.0 && min_publish_interval <= 10.0))
    return fail("expected --lcm-min-interval in [0, 10] s, found '" + std::to_string(min_publish_interval) + "'");
  return true;
}

LcmRobotOutcome RunLcmRobot(const PoseGraph& graph, const SolveOptions& options, const LcmRunOptions& lo,
                            const Poses* warm_start, const std::atomic<bool>* interrupt) {
  std::string error;
  if (!options.IsValid(&error) || !lo.IsValid(&error)) throw InvalidInput(error);
  if (options.robot < 0 || options.robot >= options.robots)
    throw InvalidInput("expected --robot K with 0 <= K < --robots " + std::to_string(options.robots) + ", found '" +
                       std::to_string(options.robot) + "'");
  RequireRankFits(options, graph.dim());
  const int K = options.robot, N = options.robots, d = graph.dim(), r = options.rank;
  const Index b = d + 1;
  const Layout layout = MakeLayout(graph, options);
  if ((lo.gather || lo.trace_snapshots) && K == 0 && !layout.full_graph)
    throw InvalidInput("--gather and --trace-snapshots need the whole graph on robot 0 (not --robot-graph)");
  const RobotView& view = layout.view;

  LcmRobotOutcome out;
  out.robot = K;
  out.own_poses = view.own_poses;
  SolveResult& result = out.result;
  result.executor = ExecutorName(ExecutorKind::kLcm);
  const double measured_rate = options.Rate() == 0.0 ? MeasureStepRate(view, options, 1000.0) : 0.0;
  ChooseStep(options, layout.facts, /*concurrent=*/true, measured_rate, &result);

  LcmTransportOptions to;
  to.url = lo.url;
  to.team = lo.team;
  to.robot = K;
  to.num_robots = N;
  to.d = d;
  to.r = r;
  to.neighbours = view.neighbours;
  to.drop_rate = lo.drop_rate;
  to.min_publish_interval = lo.min_publish_interval;
  to.seed = options.seed * 7919 + static_cast<std::uint64_t>(K);
  to.max_message_bytes = lo.max_message_bytes;
  std::unique_ptr<LcmTransport> lcm = LcmTransport::Create(to, &error);
  if (!lcm) {
    result.termination = TerminationReason::kFailed;
    result.message = error;
    return out;
  }
  Log(LogLevel::kSummary, Prefix(K) + "joined: " + [&] {
    std::ostringstream s;
    s << to << ", neighbours";
    for (int n : view.neighbours) s << ' ' << n;
    return s.str();
  }());
  // --latency: what this robot receives is held back by a fault injector (loss is LcmTransport's own,
  // counted with its other receive counters).
  std::optional<FaultInjectingTransport> delayed;
  if (options.latency > 0.0) {
    FaultInjectionOptions f = LossOptions(options, K);
    f.drop_rate = 0.0;  // LcmTransport drops
    f.latency = options.latency;
    delayed.emplace(*lcm, f);
  }
  IdTranslatingTransport wire(delayed ? static_cast<Transport&>(*delayed) : *lcm, graph);

  LcmHello hello;
  hello.num_poses = static_cast<int>(view.own_poses.size());
  hello.neighbours = view.neighbours;
  hello.gershgorin_bound = LocalGershgorinBound(view);
  double next_hello = 0.0;
  auto maybe_hello = [&](double now) {
    if (now < next_hello) return;
    lcm->PublishHello(hello);
    next_hello = now + lo.hello_period;
  };

  // The lift: robot 0 draws it from --seed (as the in-process team does); the others take robot 0's.
  Matrix lift;
  bool trace_snapshots = lo.trace_snapshots;  // robot 0's choice reaches the others in its record
  const double t_start = lcm->Now();
  if (K == 0) {
    std::mt19937 rng(static_cast<std::mt19937::result_type>(options.seed));
    lift = RandomLift(r, d, rng);
  } else {
    for (;;) {
      const double now = lcm->Now();
      maybe_hello(now);
      if (const auto team = lcm->LatestTeam()) {
        lift = team->lift;
        trace_snapshots = trace_snapshots || team->snapshots;
        break;
      }
      if (Interrupted(interrupt) || now - t_start >= options.time_limit) {
        result.termination = Interrupted(interrupt) ? TerminationReason::kInterrupted : TerminationReason::kFailed;
        result.message = "robot " + std::to_string(K) + " never heard robot 0 (the team's lift) within the time limit on " +
                         lo.url + ", team '" + lo.team + "'";
        out.counters = lcm->counters();
        return out;
      }
      Sleep(0.01);
    }
  }
  result.seconds_init = lcm->Now() - t_start;

  const AgentOptions ao = MakeAgentOptions(options, result.step, warm_start != nullptr);
  result.init = InitMethodName(ao.init);
  Agent agent(view, N, ao, lift);
  const double t_factor = lcm->Now();
  if (!agent.Initialize(warm_start, &error)) {
    result.termination = TerminationReason::kFailed;
    result.message = error;
    return out;
  }
  result.seconds_factorize = lcm->Now() - t_factor;

  // Robot 0's team record (lift and anchor), and the trace assembly of --trace-snapshots.
  LcmTeamRecord record;
  record.lift = lift;
  record.gather = lo.gather;
  record.snapshots = lo.trace_snapshots;
  Matrix X_a;
  auto refresh_anchor = [&] {
    agent.CopyState(&X_a);
    record.anchor_valid = true;
    record.anchor = X_a.leftCols(b);
  };
  std::optional<TeamAssembly> snapshots;
  std::optional<LiftedProblem> problem;
  if (layout.full_graph && (lo.trace_snapshots || lo.gather) && K == 0) problem.emplace(graph);
  if (lo.trace_snapshots && K == 0) snapshots.emplace(graph, N, r);
  std::uint64_t snapshot_seq = 0;
  std::vector<LcmPoseSet> early_finals;  // robots that finished while robot 0 still traced
  double next_team = 0.0, next_progress = 0.0;
  std::uint64_t evaluated_grid = 0;
  const double t_loop = lcm->Now(), sys_loop_start = SystemNow();

  AgentLoopHooks hooks;
  hooks.stop = interrupt;
  hooks.each_iteration = [&](double now) {
    maybe_hello(now);
    if (K == 0 && now >= next_team) {
      refresh_anchor();
      lcm->PublishTeam(record);
      next_team = now + lo.team_period;
    }
    // Snapshots at the instants of a grid on the system clock (shared by the processes of one
    // host, NTP-close across hosts), tagged with the grid index: robot 0 evaluates an index once
    // every robot's snapshot of it arrived, so the team state it scores is one instant's, not a mix
    // of robot states up to a trace period apart (which inflates the gradnorm of a moving team).
    if (trace_snapshots && agent.aligned()) {
      const double sys = SystemNow();
      const auto grid = static_cast<std::uint64_t>(std::floor(sys / options.trace_period));
      if (grid > snapshot_seq) {
        snapshot_seq = grid;
        agent.CopyState(&X_a);
        LcmPoseSet own = OwnPoseSet(graph, view, X_a, false, grid);
        if (K == 0) {
          snapshots->Add(own);
        } else {
          lcm->PublishPoseSet(own);
        }
      }
    }
    if (K == 0 && snapshots) {
      for (LcmPoseSet& s : lcm->TakePoseSets()) {
        if (s.final) {
          early_finals.push_back(std::move(s));
        } else {
          snapshots->Add(s);
        }
      }
      bool same = snapshots->Complete();
      const std::uint64_t g = snapshots->Has(0) ? snapshots->set(0)->sequence : 0;
      for (int a = 0; a < N && same; ++a) same = snapshots->Has(a) && snapshots->set(a)->sequence == g;
      if (same && g > evaluated_grid) {
        evaluated_grid = g;
        result.trace.push_back(
            EvaluateLifted(*problem, snapshots->X(), static_cast<double>(g) * options.trace_period - sys_loop_start, 0));
      }
    }
    if (options.progress_period > 0.0 && now >= next_progress) {
      std::ostringstream line;
      line << Prefix(K) << "t=" << now - t_loop << " s updates=" << agent.updates() << " local gradnorm=" << agent.last_gradnorm()
           << (agent.ready() ? "" : " (waiting for neighbours)") << (agent.done() ? " done" : "");
      if (!result.trace.empty()) line << " team gradnorm=" << result.trace.back().gradnorm;
      Log(LogLevel::kSummary, line.str());
      next_progress = now + options.progress_period;
    }
  };
  const AgentLoopResult loop = RunAgentLoop(agent, wire, LoopOptionsFrom(options, K, /*own_stop=*/true), hooks);
  lcm->FlushSeparators();  // the newest set, if coalescing still holds it
  result.termination = loop.termination;
  result.message = loop.message;
  const double opt_start = loop.first_update_time.value_or(loop.end_time);
  result.seconds_optimize = loop.end_time - opt_start;
  result.wall_seconds_optimize = result.seconds_optimize;
  result.robots = {MakeRobotReport(agent.telemetry(), agent.last_gradnorm())};
  result.total_updates = agent.updates();
  result.rate_hz = result.seconds_optimize > 0.0 ? static_cast<double>(agent.updates()) / result.seconds_optimize : 0.0;
  agent.CopyState(&X_a);

  // End: final anchor, optional gather, rounding.
  const LcmRobotSummary own_summary = SummaryOf(result.robots.front(), result.seconds_optimize, result.termination);
  LcmPoseSet own_final = OwnPoseSet(graph, view, X_a, true, snapshot_seq + 1);  // newer than any snapshot
  own_final.summary = own_summary;
  Matrix anchor;
  if (K == 0) {
    refresh_anchor();
    record.anchor_final = true;
    anchor = record.anchor;
    out.anchor_final = true;
    std::optional<TeamAssembly> team;
    if (lo.gather) {
      team.emplace(graph, N, r);
      team->Add(own_final);
    }
    const double t_end = lcm->Now();
    double complete_at = std::numeric_limits<double>::quiet_NaN();
    for (;;) {
      const double now = lcm->Now();
      if (team) {
        std::vector<LcmPoseSet> sets = lcm->TakePoseSets();
        sets.insert(sets.end(), early_finals.begin(), early_finals.end());
        early_finals.clear();
        for (const LcmPoseSet& s : sets)
          if (s.final && !team->Has(s.robot) && team->Add(s)) record.gathered.push_back(s.robot);
        std::sort(record.gathered.begin(), record.gathered.end());
        if (std::isnan(complete_at) && static_cast<int>(record.gathered.size()) == N - 1) complete_at = now;
      } else if (std::isnan(complete_at)) {
        complete_at = now;
      }
      lcm->PublishTeam(record);
      maybe_hello(now);
      if (!std::isnan(complete_at) && now - complete_at >= lo.final_linger) break;
      if (now - t_end >= (team ? lo.gather_timeout : lo.final_linger) + (team ? lo.final_linger : 0.0)) break;
      if (Interrupted(interrupt) && now - t_end >= 0.2) break;
      Sleep(0.05);
    }
    if (team) {
      for (int a = 1; a < N; ++a)
        if (!team->Has(a)) out.missing.push_back(a);
      out.gathered = out.missing.empty() && team->Complete();
      if (out.gathered) {
        std::vector<RobotReport> reports;
        for (int a = 0; a < N; ++a) reports.push_back(a == 0 ? result.robots.front() : ReportOf(team->set(a)->summary));
        result.robots = reports;
        const double own_seconds = result.seconds_optimize;
        FinishResult(graph, layout.partition, *problem, team->X(), &result);
        result.seconds_optimize = own_seconds;
        result.rate_hz = own_seconds > 0.0 ? static_cast<double>(result.total_updates) / N / own_seconds : 0.0;
        result.trace.push_back(EvaluateLifted(*problem, team->X(), loop.end_time - t_loop, result.total_updates));
        for (int a = 1; a < N; ++a) {
          const auto t = static_cast<TerminationReason>(team->set(a)->summary.termination);
          if (t == TerminationReason::kFailed && result.termination != TerminationReason::kFailed) {
            result.termination = TerminationReason::kFailed;
            result.message = "robot " + std::to_string(a) + " failed";
          }
        }
      } else {
        std::ostringstream m;
        m << "gather incomplete after " << lo.gather_timeout << " s: no final poses from robot(s)";
        for (int a : out.missing) m << ' ' << a;
        Log(LogLevel::kSummary, Prefix(K) + m.str());
        if (result.message.empty()) result.message = m.str();
      }
    }
  } else {
    const double t_end = lcm->Now();
    std::optional<LcmTeamRecord> team;
    bool gather = lo.gather;
    for (;;) {
      const double now = lcm->Now();
      team = lcm->LatestTeam();
      gather = gather || (team && team->gather);
      const bool acked = !gather || (team && std::binary_search(team->gathered.begin(), team->gathered.end(), K));
      const bool final_anchor = team && team->anchor_final;
      if (final_anchor && acked) break;
      if (now - t_end >= std::max(lo.anchor_wait, gather ? lo.gather_timeout : 0.0)) break;
      if (Interrupted(interrupt) && now - t_end >= 0.2) break;
      if (gather) lcm->PublishPoseSet(own_final);
      maybe_hello(now);
      Sleep(0.1);
    }
    if (gather && !(team && std::binary_search(team->gathered.begin(), team->gathered.end(), K)))
      Log(LogLevel::kSummary, Prefix(K) + "robot 0 did not acknowledge this robot's final poses");
    if (team && team->anchor_valid) {
      anchor = team->anchor;
      out.anchor_final = team->anchor_final;
      if (!out.anchor_final) Log(LogLevel::kSummary, Prefix(K) + "no final anchor from robot 0: rounding with its latest");
    }
  }
  if (anchor.size() == 0) anchor = X_a.leftCols(b);  // never heard an anchor: own first pose (own frame)
  const Matrix Y_a = anchor.leftCols(d);
  const Vector p_a = anchor.col(d);
  for (std::size_t k = 0; k < view.own_poses.size(); ++k) {
    const Index c = static_cast<Index>(k) * b;
    out.own_estimate.push_back(RoundPoseWithAnchor(Y_a, p_a, X_a.middleCols(c, d), X_a.col(c + d)));
  }
  out.counters = lcm->counters();
  out.peers = lcm->Hellos();
  if (!std::isfinite(X_a.sum())) {
    result.termination = TerminationReason::kFailed;
    result.message = "the iterate diverged (non-finite values): try a smaller --step";
  }
  return out;
}

}  // namespace asapp
