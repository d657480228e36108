/// \file
/// The delay-dependent step size of Theorem 1 (paper eq. (15)) and its inputs.
///
///   gamma_bar = (sqrt(1 + 8 rho alpha^2 B^2) - 1) / (4 rho alpha^2 B^2 L)  for B > 0,  1/L for B = 0,
/// with rho = Delta / N (max robot degree over team size), alpha the retraction constant,
/// B the delay bound in global updates and L the Lipschitz-type constant of eq. (12).
///
/// How asapp fills them in (printed with the step):
/// - alpha = 1: the polar retraction satisfies ||Retr_Y(V) - Y|| <= ||V|| for tangent V (its
///   output is the closest point of the Stiefel manifold to Y + V; tested numerically).
/// - L, plain gradient steps: 2 * lambda_max(Q), bounded above by Gershgorin's circle theorem,
///   max_k sum_l |Q_kl|, which every robot evaluates on its own rows of Q (its Q_aa and Q_as), so
///   the team only shares one maximum at start-up.
/// - L, preconditioned steps: 2. In the metric of the preconditioner P_a = (Q_aa + delta I)^{-1}
///   the Hessian of robot a's quadratic cost is 2 P_a^{1/2} Q_aa P_a^{1/2}, whose eigenvalues are
///   below 2; Theorem 1 is proved for the plain step, so this is the bound we *use* with
///   preconditioning (the Stiefel curvature term is not included), not one the paper proves.
/// - B: the number of global updates that can happen while a copy travels: with N robots at rate
///   lambda, a window W = comm_period + latency holds Poisson(N lambda W) updates; B is its mean
///   plus 3 standard deviations (about the 99.9% quantile), plus N - 1 for updates in flight on
///   concurrent executors (threads, MPI, LCM; 0 in simulation, where updates are instantaneous).
#ifndef ASAPP_AGENT_STEP_SIZE_H_
#define ASAPP_AGENT_STEP_SIZE_H_

#include <string>
#include <vector>

#include "asapp/graph/partition.h"

namespace asapp {

/// Inputs of eq. (15).
struct StepSizeInputs {
  double L = 1.0;       ///< Lipschitz-type constant.
  double alpha = 1.0;   ///< Retraction constant.
  double rho = 1.0;     ///< Max robot degree / robots.
  double B = 0.0;       ///< Delay bound in global updates.
  double rate_hz = 0.0; ///< Per-robot update rate used for B.
  double window_s = 0.0;  ///< comm_period + latency used for B.
  bool preconditioned = true;  ///< Which L rule was used.
};

/// Eq. (15).
double TheoremOneStep(const StepSizeInputs& in);

/// Gershgorin bound on lambda_max(Q) from the rows that robot `view` owns (its Q_aa and Q_as).
double LocalGershgorinBound(const RobotView& view);

/// Max robot degree / robots of a partitioned graph.
double RobotGraphSparsity(const std::vector<RobotView>& views);

/// Delay bound B (see file comment). `concurrent`: executor runs robots in parallel.
double DelayBound(int robots, double rate_hz, double window_s, bool concurrent);

/// Human-readable "gamma = ... (L = ..., alpha = 1, rho = ..., B = ...)".
std::string DescribeStep(double step, const StepSizeInputs& in);

}  // namespace asapp

#endif  // ASAPP_AGENT_STEP_SIZE_H_
