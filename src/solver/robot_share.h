// Private to src/solver: what a robot that runs in its own process holds for the operations it
// carries out with its team over a CertificateLink (robot_certificate.cc: the certificate;
// robot_objective.cc: the refinement's cost): its problem and edges, its Q_sa, the link and the
// traffic counters, and the link calls both need. docs/DESIGN.md "Distributed verification".
#ifndef ASAPP_SRC_SOLVER_ROBOT_SHARE_H_
#define ASAPP_SRC_SOLVER_ROBOT_SHARE_H_

#include <cstdint>
#include <vector>

#include "asapp/common/types.h"
#include "asapp/graph/partition.h"
#include "asapp/problem/local_problem.h"
#include "asapp/solver/robot_certificate.h"
#include "coarse_space.h"
#include "lifted_kernels.h"

namespace asapp {
namespace internal {

struct RobotShare {
  /// `problem` and `view` are robot `view.robot`'s of a team of `num_robots`; all outlive it.
  RobotShare(const LocalProblem& problem, const RobotView& view, int num_robots, CertificateLink& link);

  const LocalProblem& problem;
  const RobotView& view;
  int num_robots, d;
  Index cols;  // (d+1) n_a
  CertificateLink& link;
  std::vector<EdgeTerm> incident, owned;  // RobotEdgeTerms'
  SparseMatrix Q_sa;
  std::uint64_t exchanges = 0, reductions = 0;

  /// The link's calls, counted.
  void Exchange(const Matrix& V, Matrix* V_hat);
  void Sum(Matrix* m);
  double SumScalar(double x);
  double Max(double value);
  /// [X | Xhat_s] with fresh separators (one exchange).
  Matrix WithNeighbours(const Matrix& X);
  /// The team's U A U^T for every robot's coarse vectors (`coarse`: this robot's rows, own
  /// columns), A = Q - Lambda with `lambda`, Q without (null): one sum of the counts, one exchange
  /// of U's separator columns, one sum of the blocks. *offset: this robot's first coarse index.
  Matrix CoarseGram(const CoarseSpace& coarse, const Matrix* lambda, Index* offset);
  /// *out += this robot's columns of ((V U^T) inverse) U, the coarse level's correction (the
  /// coefficients V U^T are one team sum).
  void AddCoarseCorrection(const Matrix& V, const CoarseSpace& coarse, Index offset, const Matrix& inverse, Matrix* out);
};

}  // namespace internal
}  // namespace asapp

#endif  // ASAPP_SRC_SOLVER_ROBOT_SHARE_H_
