// The coarse levels of the team's two preconditioners (see asapp/solver/team_objective.h): the
// certificate's (on S = Q - Lambda, eigenvalues floored) and the refinement's (on Q + floor I).
// docs/REFINEMENT.md and "Distributed verification".
#include <algorithm>

#include "asapp/common/check.h"
#include "asapp/solver/team_objective.h"
#include "certificate_kernels.h"
#include "common/worker_pool.h"
#include "team_objective_block.h"

namespace asapp {
void TeamObjective::UseCoarseLevel(int levels) {
  refine_coarse_levels_ = std::max(0, levels);
  if (!using_coarse_level()) refine_coarse_inverse_.resize(0, 0);
}

Index TeamObjective::BuildCoarseVectors(const Matrix& X, int levels) {
  ASAPP_CHECK(X.cols() == total_cols_) << "X is not a team vector";
  ForEachRobot([&](Block& blk) { blk.coarse_space.Build(X.middleCols(blk.offset, blk.cols), d_, levels); });
  Index total = 0;
  for (auto& blk : blocks_) {
    blk->coarse_offset = total;
    total += blk->coarse_space.size();
  }
  return total;
}

Matrix TeamObjective::CoarseOperator(bool with_lambda) {
  Index total = 0;
  for (const auto& blk : blocks_) total += blk->coarse_space.size();
  // Robot a's columns of U A are non-zero only in the rows of its own coarse vectors (U_a A_aa)
  // and its neighbours' (their separator columns times Q_sa: each robot sends its coarse
  // vectors' separator columns, one exchange), and column block a of U A U^T is those rows times
  // U_a^T: every robot writes its own column block. The products run on the raw vectors
  // (U = R B, coarse_space.h), whose columns are each in at most two levels.
  Matrix S0 = Matrix::Zero(total, total);
  const Index b = d_ + 1;
  ForEachRobot([&](Block& blk) {
    const internal::CoarseSpace& own = blk.coarse_space;
    const Matrix no_lambda = Matrix::Zero(blk.lambda.rows(), blk.lambda.cols());
    Matrix rows, projected;
    internal::CertificateRows(own.raw(), Matrix(), blk.problem->Q_aa(), blk.Q_sa, with_lambda ? blk.lambda : no_lambda,
                              d_, &rows);
    own.Coefficients(rows, &projected);  // B_a A_aa U_a^T
    S0.block(blk.coarse_offset, blk.coarse_offset, own.size(), own.size()).noalias() = own.transform() * projected;
    for (int q : blk.neighbours) {
      const Block& other = *blocks_[static_cast<std::size_t>(q)];
      const Matrix& raw = other.coarse_space.raw();
      Matrix V_hat = Matrix::Zero(raw.rows(), b * static_cast<Index>(blk.source.size()));
      for (std::size_t k = 0; k < blk.source.size(); ++k) {
        const Index column = blk.source[k];
        if (column >= other.offset && column < other.offset + other.cols)
          V_hat.middleCols(static_cast<Index>(k) * b, b) = raw.middleCols(column - other.offset, b);
      }
      own.Coefficients(V_hat * blk.Q_sa, &projected);  // B_q A_qa U_a^T
      S0.block(other.coarse_offset, blk.coarse_offset, other.coarse_space.size(), own.size()).noalias() =
          other.coarse_space.transform() * projected;
    }
  });
  // The coarse vectors' separator columns travel like one team vector of their rows.
  ++traffic_.exchanges;
  for (auto& blk : blocks_)
    for (std::size_t k = 0; k < blk->neighbours.size(); ++k) {
      ++traffic_.messages_sent[static_cast<std::size_t>(blk->robot)];
      traffic_.bytes_sent[static_cast<std::size_t>(blk->robot)] +=
          blk->separators_sent_to[k] * static_cast<std::uint64_t>(blk->coarse_space.size() * (d_ + 1)) * sizeof(double);
    }
  ++traffic_.reductions;  // the blocks of U A U^T to every robot
  return 0.5 * (S0 + S0.transpose());
}

Index TeamObjective::BuildCertificateCoarseSpace(const Matrix& X, double floor_relative) {
  coarse_inverse_.resize(0, 0);
  const Index total = BuildCoarseVectors(X, 1);
  if (total == 0) return 0;
  coarse_inverse_ = internal::FlooredInverse(CoarseOperator(/*with_lambda=*/true), floor_relative * CertificateScale());
  return total;
}

Matrix TeamObjective::CoarseWeights(const Matrix& V, const Matrix& inverse) {
  Matrix coefficients = Matrix::Zero(V.rows(), inverse.rows());
  ForEachRobot([&](Block& blk) {  // its own coefficients: disjoint columns, no race
    Matrix own;
    blk.coarse_space.Coefficients(V.middleCols(blk.offset, blk.cols), &own);
    coefficients.middleCols(blk.coarse_offset, blk.coarse_space.size()) = own;
  });
  ++traffic_.reductions;  // every robot's coefficients to every robot
  // Each robot needs only its own columns of the weighted coefficients.
  Matrix weighted(V.rows(), inverse.cols());
  ForEachRobot([&](Block& blk) {
    weighted.middleCols(blk.coarse_offset, blk.coarse_space.size()).noalias() =
        coefficients * inverse.middleCols(blk.coarse_offset, blk.coarse_space.size());
  });
  return weighted;
}

void TeamObjective::CertificatePrecondition(const Matrix& V, Matrix* TV) {
  TV->resize(V.rows(), V.cols());
  ForEachRobot([&](Block& blk) {
    blk.certificate_factor.SolveRight(V.middleCols(blk.offset, blk.cols), &blk.out);
    TV->middleCols(blk.offset, blk.cols) = blk.out;
  });
  if (coarse_inverse_.size() == 0) return;
  const Matrix weighted = CoarseWeights(V, coarse_inverse_);
  ForEachRobot([&](Block& blk) {
    blk.coarse_space.AddCorrection(weighted.middleCols(blk.coarse_offset, blk.coarse_space.size()),
                                   TV->middleCols(blk.offset, blk.cols));
  });
}

void TeamObjective::BuildRefineCoarseSpace(const Matrix& X) {
  refine_coarse_inverse_.resize(0, 0);
  const Index total = BuildCoarseVectors(X, internal::RefineCoarseLevels(refine_coarse_levels_, num_robots(), X.rows()));
  if (total == 0) return;
  // U Q U^T is positive semidefinite (Q is); the floor makes it definite for a Cholesky factor.
  refine_coarse_inverse_ =
      internal::RefineCoarseInverse(CoarseOperator(/*with_lambda=*/false), internal::kRefineCoarseFloor * CertificateScale());
}

void TeamObjective::PreconditionTwoLevel(const Matrix& V, Matrix* PV) {
  PV->resize(V.rows(), V.cols());
  const Matrix weighted = CoarseWeights(V, refine_coarse_inverse_);
  ForEachRobot([&](Block& blk) {
    blk.factor.SolveRight(V.middleCols(blk.offset, blk.cols), &blk.out);
    blk.coarse_space.AddCorrection(weighted.middleCols(blk.coarse_offset, blk.coarse_space.size()), blk.out);
    internal::ProjectTangentInPlace(blk.X_a, d_, &blk.out);
    PV->middleCols(blk.offset, blk.cols) = 0.5 * blk.out;
  });
}

}  // namespace asapp
