#include "engine/agent_setup.h"

#include <algorithm>
#include <chrono>
#include <random>
#include <sstream>
#include <thread>

#include "asapp/agent/step_size.h"
#include "asapp/common/errors.h"
#include "asapp/geometry/lifted.h"
#include "asapp/problem/evaluation.h"
#include "asapp/solver/local_gradient_step.h"

namespace asapp {

TeamStepFacts ComputeTeamStepFacts(const std::vector<RobotView>& views) {
  TeamStepFacts f;
  f.robots = static_cast<int>(views.size());
  f.rho = RobotGraphSparsity(views);
  f.gershgorin_bound = 0.0;
  for (const RobotView& v : views) f.gershgorin_bound = std::max(f.gershgorin_bound, LocalGershgorinBound(v));
  return f;
}

void ChooseStep(const SolveOptions& options, const TeamStepFacts& facts, bool concurrent, double measured_rate_hz,
                SolveResult* result) {
  StepSizeInputs in;
  in.preconditioned = options.precondition;
  in.alpha = 1.0;
  in.rho = facts.rho;
  in.rate_hz = measured_rate_hz > 0.0 ? measured_rate_hz : options.Rate();
  in.window_s = options.comm_period + options.latency;
  in.B = DelayBound(facts.robots, in.rate_hz, in.window_s, concurrent);
  in.L = options.precondition ? 2.0 : 2.0 * facts.gershgorin_bound;
  result->step_inputs = in;
  if (options.step) {
    result->step_rule = StepRule::kGiven;
    result->step = *options.step;
  } else if (options.step_rule == StepRule::kTheorem1 || !options.safeguard) {
    // Without the safeguard nothing stops a long step from raising the cost: the bound.
    result->step_rule = StepRule::kTheorem1;
    result->step = TheoremOneStep(in);
  } else {
    result->step_rule = StepRule::kAuto;
    // Preconditioned: a fraction of the Newton-scaled step (the preconditioned L is 2); plain:
    // 1/L of the robots' own rows, the delay-free bound, which the safeguard backtracks from.
    result->step = options.precondition ? kDefaultPreconditionedStep : 1.0 / in.L;
  }
}

std::string DescribeChosenStep(const SolveResult& result) {
  switch (result.step_rule) {
    case StepRule::kTheorem1:
      return DescribeStep(result.step, result.step_inputs);
    case StepRule::kAuto: {
      std::ostringstream ss;
      if (result.step_inputs.preconditioned) {
        ss << "gamma = " << result.step << " (auto: preconditioned, safeguarded; --step theorem1 for the Theorem 1 bound)";
      } else {
        ss << "gamma = 1/L = " << result.step << " (auto: plain gradient, safeguarded, L = " << result.step_inputs.L
           << " [2 x Gershgorin bound of lambda_max(Q)])";
      }
      return ss.str();
    }
    case StepRule::kGiven:
      break;
  }
  return "gamma = " + std::to_string(result.step) + " (given)";
}

double MeasureStepRate(const RobotView& view, const SolveOptions& options, double fallback) {
  const LocalProblem problem(view);
  LocalGradientStepper stepper;
  LocalStepOptions so;
  so.precondition = options.precondition;
  so.step = 1e-9;  // keep the copy where it is
  std::string message;
  if (!stepper.Initialize(problem, so, &message)) return fallback;
  std::mt19937 rng(static_cast<std::mt19937::result_type>(options.seed));
  Matrix X = RandomLiftedPoint(options.rank, view.dim, static_cast<Index>(view.own_poses.size()), rng);
  const Matrix Xhat = Matrix::Zero(options.rank, (view.dim + 1) * static_cast<Index>(view.neighbour_poses.size()));
  constexpr int kSteps = 50;
  stepper.Step(Xhat, &X);  // first step sizes the work buffers
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < kSteps; ++k) stepper.Step(Xhat, &X);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return 1.0 / std::max(1e-7, seconds / kSteps);
}

double CoreShare(int robots_on_this_machine) {
  const double cores = std::max(1u, std::thread::hardware_concurrency());
  return std::min(1.0, cores / std::max(1, robots_on_this_machine));
}

void RequireRankFits(const SolveOptions& options, int dim) {
  if (options.rank < dim)
    throw InvalidInput("expected --rank >= " + std::to_string(dim) + " for a " + std::to_string(dim) + "D graph, found '" +
                       std::to_string(options.rank) + "'");
}

FaultInjectionOptions LossOptions(const SolveOptions& options, int robot) {
  FaultInjectionOptions f;
  f.drop_rate = options.drop_rate;
  f.seed = options.seed * 7919ULL + static_cast<std::uint64_t>(robot) + 1;
  return f;
}

Matrix DrawTeamLift(const SolveOptions& options, int r, int d) {
  std::mt19937 rng(static_cast<std::mt19937::result_type>(options.seed));
  return RandomLift(r, d, rng);
}

AgentOptions MakeAgentOptions(const SolveOptions& options, double step, bool warm_start) {
  AgentOptions ao;
  ao.step.step = step;
  ao.step.precondition = options.precondition;
  ao.step.safeguard = options.safeguard;
  ao.step.momentum = options.momentum;
  ao.local_solver = options.local_solver;
  ao.rtr_iterations = options.rtr_iterations;
  ao.init = warm_start ? InitMethod::kWarmStart : options.init;
  ao.grad_tol = options.LocalGradTol();
  ao.convergence_checks = options.convergence_checks;
  ao.peer_timeout = std::max(5.0, 50.0 * options.status_period);
  ao.seed = options.seed;
  // The in-loop chordal start may use a quarter of the time limit (a bound that matters only
  // across a network; the in-process executors run it in rounds, with no clock).
  ao.chordal.max_seconds = 0.25 * options.time_limit;
  ao.robust = options.robust;
  // A GNC stage ends at the latest when the robot's own test would pass on the current weights.
  if (ao.robust.stage_gradnorm == 0.0) ao.robust.stage_gradnorm = options.LocalGradTol();
  return ao;
}

void AddRobustCounters(const Agent& agent, RobotReport* report) {
  const RobustWeights& w = agent.robust();
  if (!w.enabled()) return;
  report->gnc_stage = static_cast<std::uint64_t>(w.stage());
  report->gnc_settled = w.settled() ? 1 : 0;
  report->gnc_refactorizations = agent.telemetry().robust_refactorizations;
  report->gnc_refactorize_seconds = agent.telemetry().robust_refactorize_seconds;
  report->gnc_threshold_sq = w.threshold_sq();
}

RobotReport MakeRobotReport(const AgentTelemetry& t, double final_local_gradnorm) {
  RobotReport r;
  r.updates = t.updates;
  r.messages_sent = t.messages_sent;
  r.messages_received = t.messages_received;
  r.messages_rejected = t.messages_rejected;
  r.bytes_sent = t.bytes_sent;
  r.bytes_received = t.bytes_received;
  r.init_messages_sent = t.init_messages_sent;
  r.staleness_updates_median = t.staleness_updates.Quantile(0.5);
  r.staleness_updates_p99 = t.staleness_updates.Quantile(0.99);
  r.staleness_s_median = t.staleness_s.Quantile(0.5);
  r.staleness_s_p99 = t.staleness_s.Quantile(0.99);
  r.final_local_gradnorm = final_local_gradnorm;
  return r;
}

TraceSample EvaluateLifted(const LiftedProblem& problem, const Matrix& X, double time_s, std::uint64_t updates) {
  TraceSample s;
  s.time_s = time_s;
  s.updates = updates;
  const Matrix G = problem.EuclideanGradient(X);
  s.lifted_cost = 0.5 * G.cwiseProduct(X).sum();  // tr(X Q X^T) = <X, 2XQ>/2
  s.gradnorm = problem.RiemannianGradient(X, G).norm();
  return s;
}

void FinishResult(const PoseGraph& graph, const Partition& partition, const LiftedProblem& problem, const Matrix& X,
                  SolveResult* result) {
  result->X = X;
  const TraceSample s = EvaluateLifted(problem, X, 0.0, 0);
  result->lifted_cost = s.lifted_cost;
  result->gradnorm = s.gradnorm;
  // Rounding keeps the better of the two candidates it can evaluate here: the anchor rounding
  // every robot can do alone, and the top-d subspace of the whole lifted iterate. They agree at a
  // rank-d solution; before convergence either may be worse.
  const Index anchor = static_cast<Index>(partition.poses_of_robot[0][0]);
  result->rounding_candidates.clear();
  for (RoundingMethod method : {RoundingMethod::kAnchor, RoundingMethod::kTopSubspace}) {
    Poses poses = method == RoundingMethod::kAnchor ? RoundWithAnchor(X, graph.dim(), anchor)
                                                    : RoundTopSubspace(X, graph.dim(), anchor);
    const double cost = MleCost(graph, poses);
    result->rounding_candidates.push_back({method, cost});
    if (result->rounding_candidates.size() == 1 || cost < result->cost) {
      result->poses = std::move(poses);
      result->rounding = method;
      result->cost = cost;
    }
  }
  result->init_messages = 0;
  result->total_updates = 0;
  for (const RobotReport& r : result->robots) {
    result->init_messages += r.init_messages_sent;
    result->total_updates += r.updates;
  }
  if (result->seconds_optimize > 0.0 && !result->robots.empty())
    result->rate_hz = static_cast<double>(result->total_updates) / static_cast<double>(result->robots.size()) /
                      result->seconds_optimize;
}

}  // namespace asapp
