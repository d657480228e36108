/// \file
/// TeamObjective: the whole team's cost f(X) = tr(X Q X^T) as a RiemannianObjective whose every
/// operation is carried out robot by robot from what each robot holds, so that the team can run
/// the Riemannian trust-region method (riemannian_trust_region.h) in synchronous rounds:
/// - The team vector X (r x sum_a (d+1) n_a) is the robots' own blocks side by side, robot a's
///   poses in its local order (LocalProblem). An inner product of two team vectors is a sum of
///   per-robot inner products: on one process a plain sum, across processes an all-reduce.
/// - Cost and Linearize need each robot's neighbour separators of X, HessianVectorProduct those
///   of the direction V: one exchange each (robot a sends every neighbour the columns of its own
///   separators, nothing else). Precondition and Retract are local.
/// - Robot a's block of the Riemannian gradient is its local gradient with fresh separators,
///   2 (M_a - X_a Lambda_a), M_a = X_a Q_aa + Xhat_s Q_sa summed edge by edge over its private and
///   shared edges (the residual form, accurate for large translations). Its block of the Hessian
///   is Proj_a(2 (V_a Q_aa + Vhat_s Q_sa - V_a Lambda_a)).
/// - The cost is the sum of each robot's private edges and of the shared edges it owns (the
///   lower robot id of the two endpoints), so every edge counts once.
/// - Preconditioner: block Jacobi, robot a's P_a[V_a] = Proj(1/2 V_a (Q_aa + delta I)^{-1}) with
///   its own CHOLMOD factor (the same as its local step's, local_gradient_step.h), or, after
///   UseTangentPreconditioner, the inverse of its exact Hessian block in tangent coordinates;
///   with UseCoarseLevel, plus a coarse correction over whole robots' motions (two-level).
/// docs/REFINEMENT.md has the measurements behind this choice.
#ifndef ASAPP_SOLVER_TEAM_OBJECTIVE_H_
#define ASAPP_SOLVER_TEAM_OBJECTIVE_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "asapp/common/types.h"
#include "asapp/graph/partition.h"
#include "asapp/problem/local_problem.h"
#include "asapp/solver/riemannian_trust_region.h"

namespace asapp {
namespace internal {
class WorkerPool;
}

/// What the rounds sent, per robot (team order).
struct TeamTraffic {
  std::uint64_t exchanges = 0;                ///< Rounds of separator exchange.
  std::vector<std::uint64_t> messages_sent;   ///< One per neighbour per exchange.
  std::vector<std::uint64_t> bytes_sent;      ///< Payload: r x (d+1) doubles per separator pose.
  std::uint64_t reductions = 0;               ///< Team sums (Inner, Gram, coarse coefficients).
};

/// The team's cost, robot by robot (see file comment). Not thread-safe.
class TeamObjective : public RiemannianObjective {
 public:
  /// problems[a] and views[a] are robot a's (both must outlive the object); robots 0..N-1.
  TeamObjective(std::vector<const LocalProblem*> problems, std::vector<const RobotView*> views);
  ~TeamObjective() override;
  TeamObjective(const TeamObjective&) = delete;
  TeamObjective& operator=(const TeamObjective&) = delete;

  /// Factorizes every robot's Q_aa + delta I, delta = delta_relative * max diag(Q_aa), and starts
  /// `threads` - 1 workers that share the robots' computations with the caller (the object then
  /// keeps them busy-waiting until it is destroyed). False with the robot and CHOLMOD's reason on
  /// failure.
  bool Setup(double delta_relative, std::string* message, int threads = 1);
  /// Only the workers of Setup, no factorization: enough for the certificate's operations
  /// (FactorCertificateBlocks brings its own factors).
  void UseWorkers(int threads);

  /// From now on each robot preconditions with the inverse of its exact Hessian block in tangent
  /// coordinates (src/solver/tangent_hessian.h: 2 B^T (Q_aa - Lambda_a) B, refactorized at every
  /// Linearize, from the current point on): fewer tCG iterations where the data-matrix factor
  /// preconditions badly (parking-garage), at a higher cost per iteration. Idempotent.
  void UseTangentPreconditioner();
  bool using_tangent_preconditioner() const { return tangent_mode_; }

  /// Two-level preconditioning from the next Linearize on (block Jacobi stays the fine level;
  /// not in tangent mode): the coarse vectors are each robot's rows of X_a and its translation
  /// indicator, weighted pose by pose by `levels` hat functions along its own poses (internal
  /// CoarseSpace, src/solver/coarse_space.h): the rigid and piecewise-linearly bending motions of
  /// whole robots, which block Jacobi alone corrects slowly when the team is large, its
  /// trajectories long or its robots' blocks strongly coupled. Precondition adds 1/2 ((V U^T) S_0^{-1}) U
  /// to each robot's block answer before the projection (additive Schwarz), S_0 = U Q U^T +
  /// 1e-6 max_i Q_ii I. Per Linearize one exchange of the coarse vectors and one reduction; per
  /// Precondition one reduction of coarse coefficients. In large teams fewer levels are used, so
  /// that the coarse dimension stays near 512 (at least one level). levels <= 0: block Jacobi alone.
  /// docs/REFINEMENT.md has the measurements.
  void UseCoarseLevel(int levels);
  bool using_coarse_level() const { return refine_coarse_levels_ > 0; }

  int num_robots() const { return static_cast<int>(blocks_.size()); }
  int dim() const { return d_; }
  /// Robot a's own block as columns [offset(a), offset(a) + cols(a)) of a team vector.
  Index offset(int a) const;
  Index cols(int a) const;
  /// The norm of robot a's block of the Riemannian gradient at the last Linearize (its local
  /// gradnorm with fresh separators).
  double block_gradient_norm(int a) const;
  /// Columns of a team vector.
  Index total_cols() const { return total_cols_; }

  double Cost(const Matrix& X) override;
  double Linearize(const Matrix& X, Matrix* gradient) override;
  void HessianVectorProduct(const Matrix& V, Matrix* HV) override;
  void Precondition(const Matrix& V, Matrix* PV) override;
  void Retract(const Matrix& V, Matrix* X_new) override;
  /// Team sums of the robots' shares, each robot's on the workers, added in robot order.
  double Inner(const Matrix& A, const Matrix& B) override;
  double Norm(const Matrix& A) override;
  void Axpby(double a, const Matrix& x, double b, Matrix* y) override;

  const TeamTraffic& traffic() const { return traffic_; }

  /// \name The certificate S = Q - Lambda(X), robot by robot (solver/team_certificate.h)
  /// Lambda is each robot's from the last Linearize (its own rows, fresh separators). Each row of
  /// V is one team vector of length total_cols(); the rows share every exchange.
  ///@{
  /// max_i Q_ii over the team (each robot's max diag Q_aa, then a max over robots; 1 if zero).
  double CertificateScale() const;
  /// Each robot factorizes its own block S_aa + sigma I of the certificate, sigma = shift_relative
  /// * scale, growing tenfold until the factorization succeeds (at most 20 times); the robot
  /// falls back to Q_aa + sigma I when none does. Call after Linearize. Returns the robots that
  /// fell back.
  int FactorCertificateBlocks(double shift_relative);
  /// SV = V S: robot a's columns V_a Q_aa + Vhat_s Q_sa - V_a Lambda_a (one exchange).
  void CertificateProduct(const Matrix& V, Matrix* SV);
  /// The coarse level of the certificate's preconditioner (two-level additive Schwarz): each
  /// robot's coarse vectors are the rows of its X_a and its translation indicator (the global
  /// null vectors of S at a critical point, restricted to its poses), orthonormalized locally;
  /// S_0 = U S U^T from one product of U (an exchange) and one reduction, known to every robot,
  /// inverted with its eigenvalues' magnitudes floored at floor_relative * scale. Call after
  /// FactorCertificateBlocks with the X of the last Linearize. Returns the coarse dimension.
  Index BuildCertificateCoarseSpace(const Matrix& X, double floor_relative);
  /// The block-Jacobi preconditioner alone from now on.
  void DropCertificateCoarseSpace() { coarse_inverse_.resize(0, 0); }
  /// TV: robot a's columns V_a (S_aa + sigma I)^{-1} (local), plus, when the coarse space is
  /// built, ((V U^T) S_0^+) U (the coefficients V U^T a reduction).
  void CertificatePrecondition(const Matrix& V, Matrix* TV);
  /// A B^T for team vectors in rows: the sum of the robots' shares (a team reduction).
  Matrix Gram(const Matrix& A, const Matrix& B);
  ///@}

 private:
  struct Block;
  /// Counts one exchange of `V`'s separator columns (every robot to each neighbour).
  void CountExchange(const Matrix& V);
  /// Robot `blk` receives its neighbours' separator columns of `V`: of an iterate into its Z
  /// (beside its own block), of a direction (`direction`) into its V_hat. Runs on a worker.
  void Receive(const Matrix& V, bool direction, Block& blk) const;
  void FactorizeTangent(Block& blk);
  /// Every robot's coarse vectors at X (internal CoarseSpace with `levels`) and their team offsets;
  /// returns the team's coarse dimension.
  Index BuildCoarseVectors(const Matrix& X, int levels);
  /// U A U^T robot by robot, A = Q - Lambda (with_lambda) or Q; counts the exchange and the
  /// reduction.
  Matrix CoarseOperator(bool with_lambda);
  /// The refinement's coarse level at X (UseCoarseLevel).
  void BuildRefineCoarseSpace(const Matrix& X);
  /// Precondition with the coarse level (additive, see UseCoarseLevel).
  void PreconditionTwoLevel(const Matrix& V, Matrix* PV);
  /// (V U^T) inverse: the coarse correction's weights (each robot its own coefficients, one
  /// reduction), every robot the same.
  Matrix CoarseWeights(const Matrix& V, const Matrix& inverse);
  /// fn(block) for every robot, on the workers.
  void ForEachRobot(const std::function<void(Block&)>& fn);

  int d_ = 0;
  std::vector<std::unique_ptr<Block>> blocks_;
  Index total_cols_ = 0;
  TeamTraffic traffic_;
  bool tangent_mode_ = false;
  std::unique_ptr<internal::WorkerPool> pool_;
  Matrix coarse_inverse_;  // S_0^+ (floored), every robot's copy; empty: no coarse level
  int refine_coarse_levels_ = 0;  // UseCoarseLevel's; 0: Precondition is block Jacobi alone
  Matrix refine_coarse_inverse_;  // (U A U^T)^{-1}, every robot's copy; empty: none built
};

}  // namespace asapp

#endif  // ASAPP_SOLVER_TEAM_OBJECTIVE_H_
