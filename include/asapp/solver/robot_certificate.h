/// \file
/// One robot's part of the team's certificate when every robot runs in its own process (mpi; the
/// in-process team is solver/team_certificate.h). The robot holds its rows of S = Q - Lambda(X)
/// and its block of every vector; a CertificateLink carries what crosses robots: separator-sized
/// blocks to and from the neighbours, and team sums of small matrices. Every robot runs the same
/// LOBPCG iteration on its own block: the Gram matrices are team sums that every robot receives
/// identically, so every robot takes the same decisions and ends with the same lambda_min and its
/// own block of the eigenvector. docs/DESIGN.md "Distributed verification".
#ifndef ASAPP_SOLVER_ROBOT_CERTIFICATE_H_
#define ASAPP_SOLVER_ROBOT_CERTIFICATE_H_

#include <cstdint>
#include <memory>

#include "asapp/common/types.h"
#include "asapp/graph/partition.h"
#include "asapp/problem/local_problem.h"
#include "asapp/solver/lobpcg.h"
#include "asapp/solver/team_certificate.h"

namespace asapp {

/// What crosses robots during a verification. Every robot of the team makes the same calls in the
/// same order (a phase of its own: the optimisation rests). Implementations throw
/// std::runtime_error when the team cannot complete a call (a peer gone, a timeout).
class CertificateLink {
 public:
  virtual ~CertificateLink() = default;
  /// Sends every neighbour this robot's columns of V (k x (d+1) n_a, rows = vectors) at the own
  /// poses the neighbour reads, and returns the neighbours' columns at this robot's neighbour
  /// poses (k x (d+1) m, LocalProblem order).
  virtual void Exchange(const Matrix& V, Matrix* V_hat) = 0;
  /// *m (the same shape on every robot) becomes the team sum; every robot gets the same numbers.
  virtual void Sum(Matrix* m) = 0;
  /// The team maximum of `value`.
  virtual double Max(double value) = 0;
  /// Messages and payload bytes this robot sent so far (separator blocks and its shares of sums).
  virtual std::uint64_t messages_sent() const = 0;
  virtual std::uint64_t bytes_sent() const = 0;
  /// The largest team coarse dimension worth building over this link (RobotObjective's coarse
  /// level; its Gram matrix, dimension squared, is one team sum per Linearize). 0: the default.
  virtual Index max_coarse_dimension() const { return 0; }
};

/// See file comment. Not thread-safe; one per robot.
class RobotCertificate : public RowBlockOperator {
 public:
  /// `problem` and `view` are robot `view.robot`'s of a team of `num_robots`; all outlive it.
  RobotCertificate(const LocalProblem& problem, const RobotView& view, int num_robots, CertificateLink& link);
  ~RobotCertificate() override;
  RobotCertificate(const RobotCertificate&) = delete;
  RobotCertificate& operator=(const RobotCertificate&) = delete;

  /// Lambda_a at the team iterate (this robot's block X_a, r x (d+1) n_a): one exchange.
  void Linearize(const Matrix& X_a);
  /// max_i Q_ii over the team (one max).
  double Scale();
  /// Factorizes S_aa + sigma I (sigma = shift, growing tenfold); false: Q_aa + shift I is used.
  bool FactorBlock(double shift);
  /// The coarse level (as TeamObjective::BuildCertificateCoarseSpace): one exchange and two sums.
  Index BuildCoarse(const Matrix& X_a, double floor);
  void DropCoarse();
  /// The team cost at X_a (its owned edges; one exchange and one sum).
  double Cost(const Matrix& X_a);

  Index size() const override;
  int dim() const;
  /// The team maximum of `value` (one reduction).
  double TeamMax(double value);
  void Apply(const Matrix& V, Matrix* AV) override;
  void Precondition(const Matrix& V, Matrix* TV) override;
  Matrix Gram(const Matrix& A, const Matrix& B) override;

  /// Exchanges and team sums (and maxima) made so far.
  std::uint64_t exchanges() const;
  std::uint64_t reductions() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The verification of robot `robot`'s part (VerifyTeam's, on a RobotCertificate; every robot of
/// the team calls it at once): lambda_min and the verdict (the same on every robot), this robot's
/// block of the eigenvector, its own traffic. Link failures end it with converged = false and the
/// reason in `message`.
TeamVerification VerifyRobot(RobotCertificate& certificate, int robot, const Matrix& X_a,
                             const TeamVerifyOptions& options = {});

/// The staircase's escape (solver/team_certificate.h EscapeSaddle) for this robot's block: v_a is
/// its block of the eigenvector. Every robot calls it at once and gets the same verdict.
TeamEscape EscapeSaddleRobot(RobotCertificate& certificate, const Matrix& X_a, const Matrix& v_a, double lambda,
                             Matrix* X_a_new, double initial_step = 1.0, int max_halvings = 40);

}  // namespace asapp

#endif  // ASAPP_SOLVER_ROBOT_CERTIFICATE_H_
