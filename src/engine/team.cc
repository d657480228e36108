#include "engine/team.h"

#include <algorithm>
#include <chrono>
#include <random>

#include "engine/agent_setup.h"
#include "asapp/agent/chordal_krylov.h"
#include "asapp/common/check.h"
#include "asapp/geometry/lifted.h"
#include "asapp/problem/evaluation.h"

namespace asapp {
namespace {

/// Collects what agents publish during the initialisation rounds.
class CollectingTransport : public Transport {
 public:
  void PublishSeparators(const SeparatorMessage& m) override { separators.push_back(m); }
  void PublishStatus(const StatusMessage&) override {}
  void Poll(MessageHandler&) override {}
  double Now() const override { return 0.0; }
  std::vector<SeparatorMessage> separators;
};

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

std::string TerminationName(TerminationReason reason) {
  switch (reason) {
    case TerminationReason::kConverged:
      return "converged";
    case TerminationReason::kTimeLimit:
      return "time_limit";
    case TerminationReason::kIterationLimit:
      return "iteration_limit";
    case TerminationReason::kInterrupted:
      return "interrupted";
    case TerminationReason::kFailed:
      return "failed";
  }
  return "unknown";
}

Team::Team(const PoseGraph& graph, const Partition& partition, const SolveOptions& options, const Poses* warm_start)
    : graph_(graph), partition_(partition), options_(options), warm_start_(warm_start), problem_(graph) {
  ASAPP_CHECK(options.rank >= graph.dim()) << "rank below dimension";
  for (int a = 0; a < partition.num_robots; ++a) views_.push_back(MakeRobotView(graph, partition, a));
  lift_ = DrawTeamLift(options, options.rank, graph.dim());
}

std::vector<std::vector<int>> Team::NeighbourLists() const {
  std::vector<std::vector<int>> lists;
  for (const RobotView& v : views_) lists.push_back(v.neighbours);
  return lists;
}

bool Team::Prepare(bool concurrent_executor, double measured_rate_hz, SolveResult* result) {
  ChooseStep(options_, ComputeTeamStepFacts(views_), concurrent_executor, measured_rate_hz, result);
  AgentOptions ao = MakeAgentOptions(options_, result->step, warm_start_ != nullptr);
  if (ao.robust.enabled) {
    ao.robust.symbol_keys = graph_.HasSymbolKeys();
    ao.robust.team_candidates = RobustCandidates(graph_, ao.robust.robust_odometry);
  }
  result->init = InitMethodName(ao.init);
  const auto start = std::chrono::steady_clock::now();
  agents_.clear();
  for (const RobotView& v : views_) {
    agents_.push_back(std::make_unique<Agent>(v, partition_.num_robots, ao, lift_));
    std::string error;
    if (!agents_.back()->Initialize(warm_start_, &error)) {
      result->termination = TerminationReason::kFailed;
      result->message = error;
      return false;
    }
  }
  result->seconds_factorize = Seconds(start);
  return true;
}


bool Team::InitialiseByRounds(SolveResult* result) {
  const auto start = std::chrono::steady_clock::now();
  const int n = size();
  // Spanning tree: one hop per round; chordal: synchronous block Jacobi, a few hundred rounds.
  const int max_rounds = options_.init == InitMethod::kChordal && warm_start_ == nullptr
                             ? 2 * ChordalOptions{}.max_iterations + 2 * n + 2
                             : 2 * n + 2;
  // Krylov mode: the spanning-tree rounds bring every robot into the team frame, then the team
  // solves the chordal relaxation by conjugate gradients (agent/chordal_krylov.h).
  bool krylov_pending = options_.init == InitMethod::kChordal && warm_start_ == nullptr &&
                        options_.chordal_solver != ChordalSolver::kJacobi;
  int rounds = 0;
  for (; rounds <= max_rounds; ++rounds) {
    bool all_ready = true;
    for (int a = 0; a < n; ++a) all_ready = all_ready && agent(a).ready();
    if (all_ready) break;
    if (krylov_pending && AllInTeamFrame()) {
      rounds += RunChordalKrylov();
      krylov_pending = false;
    }
    ExchangeSeparatorsOnce();
    for (int a = 0; a < n; ++a)
      if (!krylov_pending || agent(a).phase() == AgentPhase::kAligning) agent(a).InitStep();
  }
  result->init_rounds = rounds;
  result->seconds_init = Seconds(start);
  for (int a = 0; a < n; ++a) {
    if (!agent(a).ready()) {
      result->termination = TerminationReason::kFailed;
      result->message = "robot " + std::to_string(a) + " could not join the team frame (no shared loop closure path to robot 0)";
      return false;
    }
  }
  const Matrix X = Snapshot();
  const TraceSample s = Evaluate(X, 0.0, 0);
  result->initial_lifted_cost = s.lifted_cost;
  result->initial_gradnorm = s.gradnorm;
  return true;
}

void Team::ExchangeSeparatorsOnce(double now) {
  CollectingTransport wire;
  std::vector<int> senders;
  for (int a = 0; a < size(); ++a) {
    const std::size_t before = wire.separators.size();
    agent(a).PublishSeparators(wire, now, 0);
    if (wire.separators.size() > before) senders.push_back(a);
  }
  for (std::size_t k = 0; k < wire.separators.size(); ++k) {
    for (int to : views_[static_cast<std::size_t>(senders[k])].neighbours) agent(to).OnSeparators(wire.separators[k]);
  }
}

bool Team::AllInTeamFrame() {
  for (int a = 0; a < size(); ++a)
    if (agent(a).phase() == AgentPhase::kAligning) return false;
  return true;
}

int Team::RunChordalKrylov() {
  std::vector<DistributedChordal*> parts;
  std::vector<const RobotView*> views;
  for (int a = 0; a < size(); ++a) {
    parts.push_back(agent(a).chordal_part());
    views.push_back(&views_[static_cast<std::size_t>(a)]);
    if (parts.back() == nullptr) return 0;  // a robot left the chordal phase: nothing to solve together
  }
  const ChordalKrylovStats stats = SolveChordalByKrylov(parts, views);
  for (int a = 0; a < size(); ++a) {
    const auto k = static_cast<std::size_t>(a);
    agent(a).CountInitTraffic(stats.messages_sent[k], stats.bytes_sent[k]);
  }
  return stats.exchanges;
}

void Team::Relift(const std::vector<Matrix>& states) {
  ASAPP_CHECK(states.size() == agents_.size()) << "one state per robot";
  for (std::size_t a = 0; a < agents_.size(); ++a) agents_[a]->Relift(states[a]);
  options_.rank = static_cast<int>(states.front().rows());
  ExchangeSeparatorsOnce();
}

Matrix Team::Snapshot() const {
  const int d = graph_.dim();
  const Index b = d + 1;
  Matrix X(options_.rank, b * static_cast<Index>(graph_.num_poses()));
  Matrix X_a;
  for (const auto& agent : agents_) {
    agent->CopyState(&X_a);
    const auto& own = agent->view().own_poses;
    for (std::size_t k = 0; k < own.size(); ++k)
      X.middleCols(static_cast<Index>(own[k]) * b, b) = X_a.middleCols(static_cast<Index>(k) * b, b);
  }
  return X;
}

TraceSample Team::Evaluate(const Matrix& X, double time_s, std::uint64_t updates) const {
  return EvaluateLifted(problem_, X, time_s, updates);
}

void Team::Finish(const Matrix& X, SolveResult* result) const {
  result->robots.clear();
  for (const auto& agent : agents_) {
    result->robots.push_back(MakeRobotReport(agent->telemetry(), agent->last_gradnorm()));
    AddRobustCounters(*agent, &result->robots.back());
  }
  if (!agents_.empty() && agents_.front()->robust().enabled()) {
    FinishRobust(X, result);
    return;
  }
  FinishResult(graph_, partition_, problem_, X, result);
}

}  // namespace asapp
