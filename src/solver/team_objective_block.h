// Private to src/solver: one robot's share of a TeamObjective (asapp/solver/team_objective.h),
// shared by team_objective.cc (the rounds' operations) and team_objective_coarse.cc (the coarse
// levels of both preconditioners).
#ifndef ASAPP_SRC_SOLVER_TEAM_OBJECTIVE_BLOCK_H_
#define ASAPP_SRC_SOLVER_TEAM_OBJECTIVE_BLOCK_H_

#include <cstdint>
#include <memory>
#include <vector>

#include "asapp/common/types.h"
#include "asapp/problem/local_problem.h"
#include "asapp/solver/sparse_cholesky.h"
#include "asapp/solver/team_objective.h"
#include "coarse_space.h"
#include "lifted_kernels.h"
#include "tangent_hessian.h"

namespace asapp {

/// One robot's share: its problem, its edges in local blocks (own 0..n_a-1, then neighbours),
/// where its neighbour poses sit in a team vector, its factor and its buffers.
struct TeamObjective::Block {
  const LocalProblem* problem = nullptr;
  int robot = 0;
  Index offset = 0, cols = 0;
  std::vector<internal::EdgeTerm> incident;  // private and shared edges
  std::vector<internal::EdgeTerm> owned;     // private edges and the shared ones it owns
  std::vector<Index> source;                 // team column of each neighbour pose's first column
  std::vector<int> neighbours;
  std::vector<std::uint64_t> separators_sent_to;  // separator poses each neighbour receives
  SparseMatrix Q_sa;
  SparseCholesky factor;
  SparseCholesky certificate_factor;  // S_aa + sigma I, or Q_aa + sigma I (FactorCertificateBlocks)
  bool certificate_ok = false;        // the former
  Matrix gram;                        // its share of the last Gram
  internal::CoarseSpace coarse_space;  // its coarse vectors (own columns; coarse_space.h)
  Index coarse_offset = 0;            // their first index among the team's coarse vectors
  // Tangent mode: the exact Hessian block 2 B^T (Q_aa - Lambda_a) B, refactorized per point.
  std::vector<internal::EdgeTerm> private_local;  // both ends own
  Matrix shared_diagonal;                         // (d+1) x (d+1)n_a: the shared edges' own blocks
  std::unique_ptr<internal::TangentHessian> tangent;
  bool tangent_ok = false;
  double tangent_delta = 0.0;
  Matrix Z;          // [X_a | Xhat_s] at the point of the last exchange of values
  Matrix V_hat;      // neighbour columns of the last exchanged direction
  Matrix M, lambda, out, X_a;
  double cost = 0.0;   // its share of the last Cost or Linearize
  double gradnorm = 0.0;  // ||its block of the Riemannian gradient|| at the last Linearize
  double inner = 0.0;  // its share of the last Inner
};


}  // namespace asapp

#endif  // ASAPP_SRC_SOLVER_TEAM_OBJECTIVE_BLOCK_H_
