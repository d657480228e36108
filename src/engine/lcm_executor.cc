// The `lcm` executor: one robot per process over LCM (see include/asapp/engine/lcm_executor.h):
// this robot's layout, then the process lifecycle (process_team.h) on LcmTeam's collectives.
#include "asapp/engine/lcm_executor.h"

#include <optional>
#include <sstream>

#include "asapp/common/errors.h"
#include "asapp/common/logging.h"
#include "engine/agent_setup.h"
#include "asapp/geometry/rounding.h"
#include "asapp/graph/robot_graph.h"
#include "asapp/problem/lifted_problem.h"
#include "lcm_team.h"
#include "process_team.h"

namespace asapp {
namespace {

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


LcmTransportOptions TransportOptions(const SolveOptions& options, const LcmRunOptions& lo, const RobotView& view) {
  LcmTransportOptions to;
  to.url = lo.url;
  to.team = lo.team;
  to.robot = options.robot;
  to.num_robots = options.robots;
  to.d = view.dim;
  to.r = options.rank;
  to.neighbours = view.neighbours;
  to.drop_rate = lo.drop_rate;
  to.min_publish_interval = lo.min_publish_interval;
  to.seed = LossOptions(options, options.robot).seed;
  to.max_message_bytes = lo.max_message_bytes;
  to.team_key = lo.team_key;
  return to;
}

std::string DescribeJoin(const LcmTransportOptions& to, const RobotView& view) {
  std::ostringstream s;
  s << to << ", neighbours";
  for (int n : view.neighbours) s << ' ' << n;
  return s.str();
}

/// This robot's poses rounded with robot 0's anchor [Y_a p_a] (its own first pose, in its own
/// frame, when it never heard one).
Poses RoundOwnPoses(const Matrix& X_a, const Matrix& heard_anchor, int d) {
  const Index b = d + 1;
  const Matrix anchor = heard_anchor.size() > 0 ? heard_anchor : Matrix(X_a.leftCols(b));
  const Matrix Y_a = anchor.leftCols(d);
  const Vector p_a = anchor.col(d);
  Poses poses;
  for (Index c = 0; c + b <= X_a.cols(); c += b)
    poses.push_back(RoundPoseWithAnchor(Y_a, p_a, X_a.middleCols(c, d), X_a.col(c + d)));
  return poses;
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
  const int K = options.robot;
  const Layout layout = MakeLayout(graph, options);
  if ((lo.gather || lo.trace_snapshots) && K == 0 && !layout.full_graph)
    throw InvalidInput("--gather and --trace-snapshots need the whole graph on robot 0 (not --robot-graph)");

  LcmRobotOutcome out;
  out.robot = K;
  out.own_poses = layout.view.own_poses;
  std::unique_ptr<LcmTransport> lcm = LcmTransport::Create(TransportOptions(options, lo, layout.view), &error);
  if (!lcm) {
    out.result.executor = ExecutorName(ExecutorKind::kLcm);
    out.result.termination = TerminationReason::kFailed;
    out.result.message = error;
    return out;
  }
  Log(LogLevel::kSummary, Prefix(K) + "joined: " + DescribeJoin(lcm->options(), layout.view));
  std::optional<LiftedProblem> problem;
  if (K == 0 && layout.full_graph && (lo.trace_snapshots || lo.gather)) problem.emplace(graph);
  TeamEvaluation evaluation{&graph, &layout.partition, problem ? &*problem : nullptr};
  LcmTeam team(std::move(lcm), graph, layout.facts, options, lo, evaluation.problem, interrupt);
  if (K == 0 && layout.full_graph) team.SetPoseOwners(&layout.partition);
  ProcessRobotRun run = RunProcessRobot(team, layout.view, graph, K, options, warm_start,
                                        K == 0 && lo.gather ? &evaluation : nullptr);
  out.result = std::move(run.result);
  out.result.executor = ExecutorName(ExecutorKind::kLcm);
  out.anchor_final = team.anchor_final();
  out.missing = team.missing();
  out.gathered = run.team_result;
  if (K == 0 && lo.gather && !run.team_result && out.result.message.empty()) {
    std::ostringstream m;
    m << "gather incomplete after " << lo.gather_timeout << " s: no final poses from robot(s)";
    for (int a : out.missing) m << ' ' << a;
    out.result.message = m.str();
  }
  if (run.X_a.size() > 0) out.own_estimate = RoundOwnPoses(run.X_a, team.anchor(), graph.dim());
  out.counters = team.transport().counters();
  out.peers = team.transport().Hellos();
  return out;
}

}  // namespace asapp
