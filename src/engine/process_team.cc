// One robot's lifecycle in a process executor (see process_team.h).
#include "process_team.h"
#include "process_chordal.h"
#include "process_refine.h"
#include "process_verify.h"
#include "team_refine.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <random>

#include "asapp/common/logging.h"
#include "asapp/geometry/lifted.h"
#include "asapp/graph/pair_edges.h"

namespace asapp {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

/// This robot's record: the agent's counters plus its loop's outcome on the team clock.
RobotReport OwnReport(const TeamCollectives& team, const Agent& agent, const AgentLoopResult& loop,
                      double seconds_factorize) {
  RobotReport r = MakeRobotReport(agent.telemetry(), agent.last_gradnorm());
  r.termination = loop.termination;
  r.seconds_factorize = seconds_factorize;
  r.start_time = team.TeamTime(loop.start_time);
  r.end_time = team.TeamTime(loop.end_time);
  if (loop.ready_time) r.ready_time = team.TeamTime(*loop.ready_time);
  if (loop.first_update_time) r.first_update_time = team.TeamTime(*loop.first_update_time);
  r.own_poses = agent.view().own_poses.size();
  AddRobustCounters(agent, &r);
  return r;
}

/// The own run's fields of `result` after the loop.
void FillOwnResult(const Agent& agent, const AgentLoopResult& loop, const RobotReport& report, SolveResult* result) {
  result->termination = loop.termination;
  result->message = loop.message;
  result->seconds_init = loop.ready_time.value_or(loop.end_time) - loop.start_time;
  result->seconds_optimize = loop.end_time - loop.first_update_time.value_or(loop.end_time);
  result->wall_seconds_optimize = result->seconds_optimize;
  result->seconds_factorize = report.seconds_factorize;
  result->robots = {report};
  result->total_updates = agent.updates();
  result->init_messages = report.init_messages_sent;
  result->rate_hz =
      result->seconds_optimize > 0.0 ? static_cast<double>(agent.updates()) / result->seconds_optimize : 0.0;
}

void Fail(const std::string& message, SolveResult* result) {
  result->termination = TerminationReason::kFailed;
  result->message = message;
}

/// A start-up step gave up: interrupted when a stop was requested, else failed.
void GaveUp(const TeamCollectives& team, const std::string& message, SolveResult* result) {
  Fail(message, result);
  if (team.Interrupted()) result->termination = TerminationReason::kInterrupted;
}

/// The team's lifted iterate from the robots' blocks (by vertex id); false with *error when a
/// robot names a pose the graph lacks or some pose has no owner.
bool AssembleIterate(const PoseGraph& graph, const TeamFinal& team, Index r, Matrix* X, std::string* error) {
  const Index b = graph.dim() + 1;
  *X = Matrix::Zero(r, b * static_cast<Index>(graph.num_poses()));
  std::vector<bool> have(graph.num_poses(), false);
  for (std::size_t k = 0; k < team.robots.size(); ++k) {
    const RobotFinal& f = team.robots[k];
    if (f.X.rows() != r || f.X.cols() != b * static_cast<Index>(f.pose_ids.size())) {
      *error = "robot " + std::to_string(k) + " sent a lifted block of the wrong size";
      return false;
    }
    for (std::size_t j = 0; j < f.pose_ids.size(); ++j) {
      const long index = graph.IndexOf(f.pose_ids[j]);
      if (index < 0) {
        *error = "robot " + std::to_string(k) + " owns pose " + std::to_string(f.pose_ids[j]) +
                 ", which is not in the whole graph";
        return false;
      }
      X->middleCols(static_cast<Index>(index) * b, b) = f.X.middleCols(static_cast<Index>(j) * b, b);
      have[static_cast<std::size_t>(index)] = true;
    }
  }
  const auto owned = static_cast<std::size_t>(std::count(have.begin(), have.end(), true));
  if (owned != graph.num_poses()) {
    *error = "the robots own " + std::to_string(owned) + " poses, the whole graph has " +
             std::to_string(graph.num_poses());
    return false;
  }
  return true;
}

/// Edge weights named by vertex ids -> graph edges: the n-th entry of a pair is the pair's n-th
/// edge. Entries that name no edge of `graph` are counted in *unknown.
class EdgeLookup {
 public:
  explicit EdgeLookup(const PoseGraph& graph) : graph_(graph), cursor_(edges_) {
    const Measurements& ms = graph.measurements();
    for (std::size_t e = 0; e < ms.size(); ++e) edges_.Add(ms[e].i, ms[e].j, e);
  }
  /// Starts a new robot's list (occurrences count per list).
  void NewList() { cursor_ = PairEdges::Cursor(edges_); }
  std::optional<std::size_t> Find(const EdgeWeight& w) {
    const long i = graph_.IndexOf(w.i), j = graph_.IndexOf(w.j);
    if (i < 0 || j < 0) return std::nullopt;
    return cursor_.Next(static_cast<std::size_t>(i), static_cast<std::size_t>(j));
  }

 private:
  const PoseGraph& graph_;
  PairEdges edges_;
  PairEdges::Cursor cursor_;
};

/// The robust half of AssembleTeamResult: owners' weights per edge, the robots' GNC counters,
/// the held weights checked against the owners'.
void FinishRobustTeam(const TeamEvaluation& evaluation, const TeamFinal& team, const RobustOptions& options,
                      const Matrix& X, SolveResult* result) {
  const PoseGraph& graph = *evaluation.graph;
  RobustReport& r = result->robust;
  r = RobustReport{};
  r.method = "gnc-tls";
  r.settled = true;
  std::vector<double> weights(graph.num_measurements(), 1.0);
  EdgeLookup lookup(graph);
  std::size_t unknown = 0;
  for (const RobotFinal& f : team.robots) {
    r.stages = std::max(r.stages, static_cast<int>(f.report.gnc_stage));
    r.settled = r.settled && f.report.gnc_settled != 0;
    r.refactorizations += f.report.gnc_refactorizations;
    r.refactorize_seconds += f.report.gnc_refactorize_seconds;
    lookup.NewList();
    for (const EdgeWeight& w : f.owned_weights) {
      const std::optional<std::size_t> e = lookup.Find(w);
      if (e) weights[*e] = w.weight;
      unknown += e ? 0 : 1;
    }
  }
  for (const RobotFinal& f : team.robots) {
    lookup.NewList();
    for (const EdgeWeight& w : f.held_weights) {
      const std::optional<std::size_t> e = lookup.Find(w);
      unknown += e ? 0 : 1;
      if (e && weights[*e] != w.weight) ++r.shared_weight_mismatches;
    }
  }
  if (unknown > 0)
    Log(LogLevel::kSummary, "robust: " + std::to_string(unknown) + " reported edge weights name no edge of the graph");
  r.threshold_sq = team.robots.empty() ? 0.0 : team.robots.front().report.gnc_threshold_sq;
  FinishRobustResult(graph, *evaluation.partition, weights, options.weight_floor, X, result);
}

}  // namespace

TerminationReason CombineTerminations(const std::vector<TerminationReason>& t) {
  const auto any = [&t](TerminationReason r) { return std::find(t.begin(), t.end(), r) != t.end(); };
  for (TerminationReason r : {TerminationReason::kFailed, TerminationReason::kInterrupted})
    if (any(r)) return r;
  if (std::all_of(t.begin(), t.end(), [](TerminationReason r) { return r == TerminationReason::kConverged; }))
    return TerminationReason::kConverged;
  if (any(TerminationReason::kTimeLimit)) return TerminationReason::kTimeLimit;
  return any(TerminationReason::kIterationLimit) ? TerminationReason::kIterationLimit : TerminationReason::kConverged;
}

ProcessRobotRun RunProcessRobot(TeamCollectives& team, const RobotView& view, const PoseGraph& own_graph, int robot,
                                const SolveOptions& options, const Poses* warm_start, const TeamEvaluation* evaluation) {
  ProcessRobotRun run;
  SolveResult& result = run.result;
  double measured_rate = 0.0;
  const TeamStepFacts facts = team.ShareStepFacts(view, &measured_rate);
  ChooseStep(options, facts, /*concurrent=*/true, measured_rate, &result);
  AgentOptions agent_options = MakeAgentOptions(options, result.step, warm_start != nullptr);
  if (agent_options.robust.enabled) {
    // The default threshold's family: the candidates of the graph this process holds (the whole
    // graph unless --robot-graph; then pass --gnc-threshold for one team-wide threshold).
    agent_options.robust.symbol_keys = own_graph.HasSymbolKeys();
    agent_options.robust.team_candidates = RobustCandidates(own_graph, agent_options.robust.robust_odometry);
  }
  result.init = InitMethodName(agent_options.init);
  Matrix lift;
  std::string error;
  if (!team.ShareLift(options.rank, own_graph.dim(), &lift, &error)) {
    GaveUp(team, error, &result);
    return run;
  }

  const Clock::time_point factorize_start = Clock::now();
  Agent agent(view, options.robots, agent_options, lift);
  const bool ok = agent.Initialize(warm_start, &error);
  const double seconds_factorize = SecondsSince(factorize_start);
  if (!team.AllOk(ok, &error)) {
    GaveUp(team, error, &result);
    return run;
  }
  const Clock::time_point loop_start = Clock::now();  // the time limit covers the chordal rounds too
  double seconds_chordal = 0.0;
  if (ChordalInRounds(options, warm_start != nullptr) && !RunChordalOverLink(team, agent, &seconds_chordal, &error)) {
    GaveUp(team, error, &result);
    return run;
  }
  Transport* wire = team.BeginLoop(agent, &error);
  if (wire == nullptr) {
    GaveUp(team, error, &result);
    return run;
  }

  std::atomic<bool> stop{false};
  AgentLoopHooks hooks;
  hooks.stop = &stop;
  hooks.each_iteration = [&](double now) { team.EachIteration(now, agent, &stop); };
  AgentLoopOptions first = LoopOptionsFrom(options, robot, /*own_stop=*/true);
  first.time_limit = std::max(options.time_limit - seconds_chordal, 1e-3);
  const bool refine = options.RefineInRounds();
  first.stop_when_team_ready = refine;
  AgentLoopResult loop = RunAgentLoop(agent, *wire, first, hooks);
  loop.start_time -= seconds_chordal;  // initialisation began with the rounds
  team.EndLoop(loop);
  if (refine && !RefineThenLoop(team, agent, own_graph, options, [&] { return SecondsSince(loop_start); }, hooks, *wire, &loop,
                                 &result.refine, &error)) {
    GaveUp(team, error, &result);
    return run;
  }
  std::optional<VerificationReport> verification;
  if (options.verify) {
    const RunLoopAgain again = [&](AgentLoopResult* next, std::string* why) {
      Transport* reopened = team.BeginLoop(agent, why);
      if (reopened == nullptr) return false;
      stop.store(false);
      *next = RunAgentLoop(agent, *reopened, LoopOptionsFrom(options, robot, /*own_stop=*/true), hooks);
      team.EndLoop(*next);
      return true;
    };
    verification = VerifyProcessRobot(team, agent, robot, options, again, &loop);
  }
  agent.CopyState(&run.X_a);

  RobotFinal mine;
  mine.report = OwnReport(team, agent, loop, seconds_factorize);
  // No update since the rounds (their Relift reset it): its local gradnorm is its block of the
  // rounds' last gradient.
  if (!std::isfinite(mine.report.final_local_gradnorm) && std::isfinite(result.refine.robot_gradnorm))
    mine.report.final_local_gradnorm = result.refine.robot_gradnorm;
  mine.message = loop.message;
  for (std::size_t p : view.own_poses) mine.pose_ids.push_back(own_graph.id(p));
  mine.X = run.X_a;
  if (agent.robust().enabled()) {
    agent.robust().ReportWeights(&mine.owned_weights, &mine.held_weights);
    for (auto* list : {&mine.owned_weights, &mine.held_weights})
      for (EdgeWeight& w : *list) {
        w.i = own_graph.id(static_cast<std::size_t>(w.i));
        w.j = own_graph.id(static_cast<std::size_t>(w.j));
      }
  }
  FillOwnResult(agent, loop, mine.report, &result);
  if (verification) result.verification = *verification;
  if (!std::isfinite(run.X_a.sum())) Fail("the iterate diverged (non-finite values): try a smaller --step", &result);
  std::optional<TeamFinal> final_team = team.Gather(mine);
  if (final_team && evaluation != nullptr) {
    AssembleTeamResult(*evaluation, *final_team, options.robust, &result);
    ReportRobustStages(options, &result);
    run.team_result = true;
  }
  return run;
}

void AssembleTeamResult(const TeamEvaluation& evaluation, const TeamFinal& team, const RobustOptions& robust,
                        SolveResult* result) {
  std::vector<TerminationReason> terminations;
  result->robots.clear();
  result->message.clear();
  double start_min = std::numeric_limits<double>::infinity(), ready_max = 0.0, end_max = 0.0;
  result->seconds_factorize = 0.0;
  for (std::size_t k = 0; k < team.robots.size(); ++k) {
    const RobotReport& r = team.robots[k].report;
    result->robots.push_back(r);
    terminations.push_back(r.termination);
    if (r.termination == TerminationReason::kFailed && result->message.empty())
      result->message = team.robots[k].message.empty() ? "robot " + std::to_string(k) + " failed"
                                                       : team.robots[k].message;
    start_min = std::min(start_min, r.start_time);
    ready_max = std::max(ready_max, r.ready_time.value_or(r.end_time));
    end_max = std::max(end_max, r.end_time);
    result->seconds_factorize = std::max(result->seconds_factorize, r.seconds_factorize);
  }
  result->termination = CombineTerminations(terminations);
  result->seconds_init = std::isfinite(start_min) ? std::max(0.0, ready_max - start_min) : 0.0;
  result->seconds_optimize = std::max(0.0, end_max - ready_max);
  result->wall_seconds_optimize = result->seconds_optimize;
  result->trace.clear();
  for (TraceSample s : team.trace) {
    s.time_s = std::max(0.0, s.time_s - ready_max);
    result->trace.push_back(s);
  }
  Matrix X;
  std::string error;
  if (!AssembleIterate(*evaluation.graph, team, result->robots.empty() ? 0 : team.robots.front().X.rows(), &X, &error))
    return Fail(error, result);
  if (robust.enabled) {
    FinishRobustTeam(evaluation, team, robust, X, result);
  } else {
    FinishResult(*evaluation.graph, *evaluation.partition, *evaluation.problem, X, result);
    // The gathered set must not cost more than the team's last evaluated snapshot (the robots
    // only descend from there): a set that does was forged or corrupted on its way.
    if (!team.trace.empty() && std::isfinite(result->lifted_cost)) {
      const double last = team.trace.back().lifted_cost;
      if (result->lifted_cost > last + kGatheredCostTolerance * std::abs(last) + 1e-9) {
        std::ostringstream m;
        m << "refusing the gathered estimate: its lifted cost " << result->lifted_cost
          << " is above the team's last evaluated cost " << last << " (a forged or corrupted final set?)";
        result->poses.clear();  // nothing of it is written
        result->X.resize(0, 0);
        return Fail(m.str(), result);
      }
    }
  }
  result->trace.push_back(EvaluateLifted(*evaluation.problem, X, result->seconds_optimize, result->total_updates));
  result->initial_lifted_cost = result->trace.front().lifted_cost;
  result->initial_gradnorm = result->trace.front().gradnorm;
  if (!std::isfinite(result->lifted_cost) || !std::isfinite(result->gradnorm))
    Fail("the iterate diverged (non-finite cost): try a smaller --step", result);
}

}  // namespace asapp
