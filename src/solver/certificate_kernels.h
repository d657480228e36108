// Private to src/solver: one robot's share of the certificate S = Q - Lambda(X), the same for the
// in-process team (team_objective.cc) and for a robot alone in its process (robot_certificate.cc):
// its edges in local blocks, its Lambda blocks, its rows of a product V S, its block factor and
// its coarse vectors. docs/DESIGN.md "Distributed verification".
#ifndef ASAPP_SRC_SOLVER_CERTIFICATE_KERNELS_H_
#define ASAPP_SRC_SOLVER_CERTIFICATE_KERNELS_H_

#include <string>
#include <vector>

#include "asapp/common/types.h"
#include "asapp/graph/partition.h"
#include "asapp/problem/local_problem.h"
#include "asapp/solver/sparse_cholesky.h"
#include "coarse_space.h"
#include "lifted_kernels.h"

namespace asapp {
namespace internal {

/// Local block of global pose `pose`: own poses first, then neighbours (LocalProblem's order).
Index LocalBlock(const LocalProblem& problem, std::size_t pose);

/// Robot `view.robot`'s edges in local blocks (own 0..n_a-1, then neighbours in LocalProblem
/// order): `incident` its private and shared edges, `owned` the private ones and the shared ones
/// it owns (lower robot id), `private_local` those with both ends its own. Any may be null.
void RobotEdgeTerms(const LocalProblem& problem, const RobotView& view, std::vector<EdgeTerm>* incident,
                    std::vector<EdgeTerm>* owned, std::vector<EdgeTerm>* private_local);

/// Lambda_a (d x d n_a) at Z = [X_a | Xhat_s] (fresh separators) from its incident edges, the
/// residual form (accurate for large translations); *M gets its columns of X Q.
void RobotLambda(const Matrix& Z, const std::vector<EdgeTerm>& incident, Index own_cols, int d, Matrix* M,
                 Matrix* lambda);

/// out = V_a Q_aa + V_hat Q_sa - V_a Lambda_a: the robot's columns of V S (V_hat: the neighbours'
/// separator columns of V; may have no columns).
void CertificateRows(const Matrix& V_a, const Matrix& V_hat, const SparseMatrix& Q_aa, const SparseMatrix& Q_sa,
                     const Matrix& lambda, int d, Matrix* out);

/// Factorizes S_aa + sigma I (Q_aa - Lambda_a, assembled by CertificateAssembler) with sigma =
/// shift, then 10x, up to 20 tries. When none works, factorizes Q_aa + shift I instead (positive
/// definite: the preconditioner's fallback) and returns false.
bool FactorCertificateBlock(const SparseMatrix& Q_aa, const Matrix& lambda, int d, double shift,
                            SparseCholesky* factor);

/// Factorizes Q_aa + delta I, delta = delta_relative * max diag Q_aa (the block-Jacobi factor of
/// the refinement, as the local step's); *scale gets max diag Q_aa (1 when zero). False with
/// CHOLMOD's reason in *why.
bool FactorShiftedBlock(const SparseMatrix& Q_aa, double delta_relative, SparseCholesky* factor, double* scale,
                        std::string* why);

/// The robot's coarse vectors (CoarseSpace) are in coarse_space.h.

/// The refinement's coarse level (TeamObjective::UseCoarseLevel, RobotObjective): |eigenvalues|
/// of U Q U^T below this fraction of max_i Q_ii are raised to it (the team's own gauge directions,
/// all robots' X rows together and the common translation, are null vectors at a critical point).
/// Measured on kitti_00 and manhattan (5 robots): 1e-5 and 1e-6 alike, 1e-9 and below 2x more
/// tCG iterations, 1e-3 and above no gain over block Jacobi.
constexpr double kRefineCoarseFloor = 1e-6;
/// The coarse dimension a team keeps by default (RefineCoarseLevels).
constexpr Index kRefineCoarseMaxDimension = 512;
/// The levels a team of `robots` at rank `rank` uses of the `levels` asked for: S_0 is dense and
/// every robot factors it (O(dim^3) per Linearize; 3,072 vectors at 128 robots and 4 levels took
/// seconds), so the coarse dimension stays near 512 (16 robots at rank 5 keep 4 levels, 64 get
/// one; at least one), or near `max_dimension` when the link asks for less
/// (CertificateLink::max_coarse_dimension).
int RefineCoarseLevels(int levels, int robots, Index rank, Index max_dimension = kRefineCoarseMaxDimension);

/// The refinement's (U Q U^T + floor I)^{-1} (symmetrized first; Cholesky, or FlooredInverse when
/// rounding made it indefinite).
Matrix RefineCoarseInverse(const Matrix& UQU, double floor);

/// (S_0)^+ with |eigenvalues| floored at `floor` (symmetric, SPD).
Matrix FlooredInverse(const Matrix& S0, double floor);

}  // namespace internal
}  // namespace asapp

#endif  // ASAPP_SRC_SOLVER_CERTIFICATE_KERNELS_H_
