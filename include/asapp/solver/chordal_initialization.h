/// \file
/// Chordal initialization of pose-graph optimization: relaxed rotations by sparse linear least
/// squares, projected to SO(d), then translations by linear least squares with the rotations fixed.
///
/// Graph-agnostic: it sees only d, the number of poses n and a Measurements list over indices
/// 0..n-1, so a robot can call it on its own measurements (the distributed solver's initialization)
/// as well as the centralized solver on a whole graph.
///
/// 1. Rotations (Carlone et al., "Initialization techniques for 3D SLAM", ICRA 2015; the chordal
///    initialization of SE-Sync, Rosen et al. IJRR 2019): drop R_k in SO(d) to R_k in R^{d x d} and minimise
///      sum_edges kappa_ij ||R_j - R_i Rtilde_ij||_F^2 = tr(R L_rot R^T),   R = [R_1 ... R_n],
///    with L_rot the rotation connection Laplacian (dn square; blocks L_ii += kappa I,
///    L_jj += kappa I, L_ij = -kappa Rtilde_ij, L_ji = -kappa Rtilde_ij^T), subject to R_a = I for
///    one anchor a per connected component. The free blocks solve L_ff R_f^T = -L_fa (one sparse
///    Cholesky solve with d right-hand sides); each block is then projected to SO(d)
///    (U diag(1, .., det(U V^T)) V^T of its SVD).
/// 2. Translations: with the rotations fixed, minimise sum_edges tau_ij ||t_j - t_i - R_i ttilde_ij||^2.
///    With the rows t_k^T stacked into T (n x d) and L_tau the tau-weighted graph Laplacian this is
///    L_tau T = B, B_j += tau (R_i ttilde_ij)^T, B_i -= tau (R_i ttilde_ij)^T, again with t_a = 0 at
///    each anchor, solved by one sparse Cholesky with d right-hand sides.
/// The anchor of a component is its smallest pose index; a pose that no measurement touches is the
/// identity. The result is therefore expressed in the frame of pose 0 for a connected graph.
#ifndef ASAPP_SOLVER_CHORDAL_INITIALIZATION_H_
#define ASAPP_SOLVER_CHORDAL_INITIALIZATION_H_

#include <cstddef>
#include <optional>
#include <string>

#include "asapp/geometry/pose.h"
#include "asapp/graph/measurement.h"

namespace asapp {

/// Chordal initial estimate of n poses in SE(d) from the measurements `ms` (indices < n, d 2 or 3).
/// Returns std::nullopt, with the reason in `message` when given, only if a sparse factorization
/// fails numerically (not expected for positive weights).
std::optional<Poses> ChordalInitialization(int d, std::size_t n, const Measurements& ms,
                                           std::string* message = nullptr);

/// Step 1 alone: the chordal rotations (projected to SO(d)), one per pose.
std::optional<std::vector<Matrix>> ChordalRotations(int d, std::size_t n, const Measurements& ms,
                                                    std::string* message = nullptr);

/// Step 2 alone: the least-squares translations for fixed rotations (one d x d rotation per pose).
std::optional<Poses> TranslationsForRotations(int d, std::size_t n, const Measurements& ms,
                                              const std::vector<Matrix>& rotations, std::string* message = nullptr);

}  // namespace asapp

#endif  // ASAPP_SOLVER_CHORDAL_INITIALIZATION_H_
