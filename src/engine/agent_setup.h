/// \file
/// What every executor does around its agents, whatever runs them (in-process team, one MPI rank,
/// one LCM process): choose the step from team-wide quantities, derive one agent's options from
/// the solve options, and turn a final lifted iterate plus per-robot telemetry into a SolveResult.
#ifndef ASAPP_ENGINE_AGENT_SETUP_H_
#define ASAPP_ENGINE_AGENT_SETUP_H_

#include <string>
#include <vector>

#include "asapp/agent/agent.h"
#include "asapp/engine/solve_options.h"
#include "asapp/engine/solve_result.h"
#include "asapp/graph/partition.h"
#include "asapp/problem/lifted_problem.h"
#include "asapp/transport/fault_injection.h"

namespace asapp {

/// Team-wide quantities the step rule needs. With the whole graph, TeamStepFacts(views) gives
/// them; a process that holds only its own part shares them at start-up (max of each).
struct TeamStepFacts {
  int robots = 1;                ///< Team size N.
  double rho = 1.0;              ///< Max robot degree / N.
  double gershgorin_bound = 1.0; ///< Max over robots of LocalGershgorinBound (plain steps' L / 2).
};
TeamStepFacts ComputeTeamStepFacts(const std::vector<RobotView>& views);

/// The step and its inputs, into result->step / step_rule / step_inputs:
/// - given (--step X): X;
/// - theorem1, or auto with the safeguard off: the Theorem 1 bound (agent/step_size.h);
/// - auto: preconditioned kDefaultPreconditionedStep, plain gradient 1/L (L = 2 x the Gershgorin
///   bound, the bound without delay), both safeguarded (the Armijo test of LocalGradientStepper).
/// `concurrent`: robots run in parallel (threads, mpi, lcm); `measured_rate_hz` replaces
/// options.Rate() in Theorem 1's B when > 0 (for --rate 0).
void ChooseStep(const SolveOptions& options, const TeamStepFacts& facts, bool concurrent, double measured_rate_hz,
                SolveResult* result);

/// One line for the solve's tail: "gamma = ... (auto: ...)", Theorem 1 with its inputs, or given.
std::string DescribeChosenStep(const SolveResult& result);

/// Updates per second of one robot's local step on one core of this machine (a few steps on a
/// copy of its problem; for --rate 0, where B of the step rule needs a rate). `fallback` when the
/// copy cannot be set up. Executors scale it by the share of cores each robot gets.
double MeasureStepRate(const RobotView& view, const SolveOptions& options, double fallback);

/// min(1, cores / robots): the share of a core each of that many robot threads or ranks gets.
double CoreShare(int robots_on_this_machine);

/// Throws InvalidInput unless options.rank >= dim (the relaxation holds the d x d rotations).
void RequireRankFits(const SolveOptions& options, int dim);

/// The fault injector of robot `robot` for --drop-rate (seeded from --seed and the robot).
FaultInjectionOptions LossOptions(const SolveOptions& options, int robot);

/// The team's lift (r x d, orthonormal columns): RandomLift from --seed, the same on every
/// executor (robot 0 draws it in the process executors and shares it).
Matrix DrawTeamLift(const SolveOptions& options, int r, int d);

/// Edges of `graph` that --robust gnc-tls may reweigh: the loop closures, or every edge with
/// --robust-odometry (graph/odometry.h). The default threshold's family size.
std::size_t RobustCandidates(const PoseGraph& graph, bool robust_odometry);

/// One agent's options for this solve and step. `warm_start`: poses were given (--initial).
AgentOptions MakeAgentOptions(const SolveOptions& options, double step, bool warm_start);

/// summary.json's per-robot record from an agent's telemetry.
RobotReport MakeRobotReport(const AgentTelemetry& telemetry, double final_local_gradnorm);
/// Robust runs: its GNC stage, settled flag, refactorizations and threshold into `report`
/// (nothing otherwise).
void AddRobustCounters(const Agent& agent, RobotReport* report);

/// Global metrics of X (lifted cost, Riemannian gradnorm).
TraceSample EvaluateLifted(const LiftedProblem& problem, const Matrix& X, double time_s, std::uint64_t updates);

/// Fills result->X, lifted_cost, gradnorm, poses (the cheaper of anchor rounding at robot 0's
/// first pose and top-subspace rounding, both in rounding_candidates), cost,
/// and the totals from result->robots (init_messages, total_updates, rate_hz when
/// seconds_optimize > 0). result->robots must be filled already (one record per robot).
void FinishResult(const PoseGraph& graph, const Partition& partition, const LiftedProblem& problem, const Matrix& X,
                  SolveResult* result);

/// The end of a robust run once each edge's owner weight is known (`weights`, graph order):
/// result->robust's per-edge vectors, edges_rejected and kept_components (owners from the partition: the lower
/// robot of the two ends), then FinishResult on the weighted graph (kappa, tau times the weight,
/// floored at `weight_floor`) and the residuals at the rounded poses. The caller fills the rest
/// of result->robust (stages, settled, threshold, refactorizations, mismatches).
void FinishRobustResult(const PoseGraph& graph, const Partition& partition, const std::vector<double>& weights,
                        double weight_floor, const Matrix& X, SolveResult* result);

}  // namespace asapp

#endif  // ASAPP_ENGINE_AGENT_SETUP_H_
