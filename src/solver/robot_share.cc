// What a robot in its own process shares with its team over a link (see robot_share.h).
#include "robot_share.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "asapp/problem/sparse_product.h"
#include "certificate_kernels.h"

namespace asapp {
namespace internal {

RobotShare::RobotShare(const LocalProblem& p, const RobotView& v, int n, CertificateLink& l)
    : problem(p), view(v), num_robots(n), d(p.dim()), cols((p.dim() + 1) * p.num_own_poses()), link(l) {
  RobotEdgeTerms(p, v, &incident, &owned, nullptr);
  Q_sa = p.Q_as().transpose();
  Q_sa.makeCompressed();
}

void RobotShare::Exchange(const Matrix& V, Matrix* V_hat) {
  ++exchanges;
  link.Exchange(V, V_hat);
}

void RobotShare::Sum(Matrix* m) {
  ++reductions;
  link.Sum(m);
}

double RobotShare::SumScalar(double x) {
  Matrix m(1, 1);
  m(0, 0) = x;
  Sum(&m);
  return m(0, 0);
}

double RobotShare::Max(double value) {
  ++reductions;
  return link.Max(value);
}

Matrix RobotShare::WithNeighbours(const Matrix& X) {
  Matrix hat;
  Exchange(X, &hat);
  Matrix Z(X.rows(), cols + hat.cols());
  Z << X, hat;
  return Z;
}

Matrix RobotShare::CoarseGram(const CoarseSpace& coarse, const Matrix* lambda, Index* offset) {
  // Every robot's count, then the offsets (the same on every robot).
  Matrix counts = Matrix::Zero(1, num_robots);
  counts(0, view.robot) = static_cast<double>(coarse.size());
  Sum(&counts);
  Index total = 0, most = 0;
  std::vector<Index> first(static_cast<std::size_t>(num_robots)), count(first.size());
  for (int b = 0; b < num_robots; ++b) {
    const auto u = static_cast<std::size_t>(b);
    first[u] = total;
    count[u] = static_cast<Index>(std::lround(counts(0, b)));
    total += count[u];
    most = std::max(most, count[u]);
  }
  *offset = first[static_cast<std::size_t>(view.robot)];
  if (total == 0) return Matrix();
  // This robot's rows of U are its coarse vectors, zero elsewhere; its columns of U A need its
  // neighbours' rows at its neighbour poses (one exchange of every robot's own rows, padded to
  // the team's largest count, placed at the owner's offset): U_hat Q_sa, plus its own rows
  // U_a A_aa. Its share of U A U^T is the row block U_a (U A)^T, taken in the coarse vectors'
  // raw coordinates (CoarseSpace::Coefficients) rather than over all of U. Both the exchanged
  // rows and the summed share are contiguous in memory, so a link that skips zeros sends only
  // them (engine/lcm_certificate_link.h).
  const Matrix own = coarse.dense();
  Matrix mine = Matrix::Zero(most, cols), mine_hat, UA, own_rows, G_rows;
  mine.topRows(own.rows()) = own;
  Exchange(mine, &mine_hat);
  const Index b1 = d + 1;
  Matrix U_hat = Matrix::Zero(total, mine_hat.cols());
  for (std::size_t s = 0; s < view.neighbour_pose_owner.size(); ++s) {
    const auto owner = static_cast<std::size_t>(view.neighbour_pose_owner[s]);
    const Index c = static_cast<Index>(s) * b1;
    U_hat.block(first[owner], c, count[owner], b1) = mine_hat.block(0, c, count[owner], b1);
  }
  UA = U_hat.cols() > 0 ? Matrix(U_hat * Q_sa) : Matrix::Zero(total, cols);
  if (lambda != nullptr) {
    CertificateRows(own, Matrix(), problem.Q_aa(), Q_sa, *lambda, d, &own_rows);
  } else {
    MultiplyRight(own, problem.Q_aa(), &own_rows);
  }
  UA.middleRows(*offset, own.rows()) += own_rows;
  coarse.Coefficients(UA, &G_rows);  // (U A) U_a^T: total x K_a
  // The team sums G^T, whose share from this robot is a block of whole columns.
  Matrix Gt = Matrix::Zero(total, total);
  Gt.middleCols(*offset, own.rows()) = G_rows;
  Sum(&Gt);
  return Gt.transpose();
}

void RobotShare::AddCoarseCorrection(const Matrix& V, const CoarseSpace& coarse, Index offset, const Matrix& inverse,
                                     Matrix* out) {
  Matrix coefficients = Matrix::Zero(V.rows(), inverse.rows()), own;
  coarse.Coefficients(V, &own);
  coefficients.middleCols(offset, coarse.size()) = own;
  Sum(&coefficients);
  // Only this robot's columns of the weighted coefficients are needed.
  const Matrix weighted = coefficients * inverse.middleCols(offset, coarse.size());
  coarse.AddCorrection(weighted, *out);
}

}  // namespace internal
}  // namespace asapp
