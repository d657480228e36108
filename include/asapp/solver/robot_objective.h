/// \file
/// RobotObjective: one robot's part of the team's cost when every robot runs in its own process,
/// as a RiemannianObjective over its own block X_a, so that every robot can run the Riemannian
/// trust-region method (riemannian_trust_region.h) in lockstep with the others: the per-process
/// counterpart of the in-process TeamObjective (team_objective.h), with the same formulas.
/// - What crosses robots goes over a CertificateLink (robot_certificate.h): Cost, Linearize and
///   HessianVectorProduct exchange separator columns with the neighbours; every inner product,
///   norm and cost is a team sum that every robot receives with the same bits.
/// - MinimizeTrustRegion takes every decision from those sums (accepting a step, the radius, the
///   stopping tests), so robots that start from the same team iterate take the same steps and
///   make the same link calls in the same order. Anything local that could stop one robot alone
///   (a wall-clock limit, Ctrl-C) must be agreed first (a team maximum), or the team deadlocks.
/// - Precondition is block Jacobi (its Q_aa + delta I factor) plus, with UseCoarseLevel, the same
///   coarse level of whole robots' motions as TeamObjective's, built at every Linearize (one
///   exchange of the coarse vectors and two sums) and applied with one sum per call.
/// docs/REFINEMENT.md.
#ifndef ASAPP_SOLVER_ROBOT_OBJECTIVE_H_
#define ASAPP_SOLVER_ROBOT_OBJECTIVE_H_

#include <cstdint>
#include <memory>
#include <string>

#include "asapp/common/types.h"
#include "asapp/graph/partition.h"
#include "asapp/problem/local_problem.h"
#include "asapp/solver/riemannian_trust_region.h"
#include "asapp/solver/robot_certificate.h"

namespace asapp {

/// See file comment. Not thread-safe; one per robot; the link's calls throw when the team cannot
/// complete them.
class RobotObjective : public RiemannianObjective {
 public:
  /// `problem` and `view` are robot `view.robot`'s of a team of `num_robots`; all outlive it.
  RobotObjective(const LocalProblem& problem, const RobotView& view, int num_robots, CertificateLink& link);
  ~RobotObjective() override;
  RobotObjective(const RobotObjective&) = delete;
  RobotObjective& operator=(const RobotObjective&) = delete;

  /// Factorizes Q_aa + delta I, delta = delta_relative * max diag Q_aa (local; no link call).
  bool Setup(double delta_relative, std::string* message);
  /// The coarse level from the next Linearize on (TeamObjective::UseCoarseLevel's; the same
  /// levels on every robot). levels <= 0: block Jacobi alone.
  void UseCoarseLevel(int levels);

  double Cost(const Matrix& X_a) override;
  double Linearize(const Matrix& X_a, Matrix* gradient) override;
  void HessianVectorProduct(const Matrix& V, Matrix* HV) override;
  void Precondition(const Matrix& V, Matrix* PV) override;
  void Retract(const Matrix& V, Matrix* X_new) override;
  double Inner(const Matrix& A, const Matrix& B) override;
  double Norm(const Matrix& A) override;

  /// ||this robot's block of the gradient|| at the last Linearize (its local gradnorm there).
  double last_gradient_norm() const;
  /// The neighbours' separator values the last Linearize received (r x (d+1) m, LocalProblem
  /// order; empty before the first): what the robot's GNC stage test reads in rounds.
  const Matrix& last_neighbour_values() const;
  /// The team maximum of `value` (one reduction): for agreed stops.
  double TeamMax(double value);
  /// *m (the same shape on every robot) becomes the team sum (one reduction).
  void TeamSum(Matrix* m);
  /// Exchanges and team sums (and maxima) made so far.
  std::uint64_t exchanges() const;
  std::uint64_t reductions() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace asapp

#endif  // ASAPP_SOLVER_ROBOT_OBJECTIVE_H_
