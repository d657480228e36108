/// \file
/// The connection Laplacian Q of a set of measurements (docs/DESIGN.md "The rank-r relaxation and Q"; SE-Sync's "Q").
///
/// With X_k = [Y_k p_k] (r x (d+1)) and the homogeneous measurement T_ij = [[R_ij, t_ij], [0, 1]],
/// the residual of an edge is X_j - X_i T_ij and its cost is tr((X_j - X_i T_ij) W (...)^T) with
/// W = diag(kappa I_d, tau). Summing over edges gives f(X) = tr(X Q X^T), whose blocks are
///   Q_jj += W,  Q_ii += T_ij W T_ij^T,  Q_ij += -T_ij W,  Q_ji += -W T_ij^T.
/// Q is symmetric PSD, (d+1)n square, with the block sparsity of the pose graph. No factor 1/2.
#ifndef ASAPP_PROBLEM_CONNECTION_LAPLACIAN_H_
#define ASAPP_PROBLEM_CONNECTION_LAPLACIAN_H_

#include <vector>

#include "asapp/common/types.h"
#include "asapp/graph/measurement.h"

namespace asapp {

/// Q over `num_blocks` poses for the measurements `ms`, where pose index k of a measurement goes
/// to block `block_of_pose[k]` (every endpoint must map to a block in [0, num_blocks)).
SparseMatrix BuildConnectionLaplacian(int d, const Measurements& ms, const std::vector<Index>& block_of_pose,
                                      Index num_blocks);

/// Q with the identity mapping: pose k is block k, n blocks.
SparseMatrix BuildConnectionLaplacian(int d, std::size_t n, const Measurements& ms);

}  // namespace asapp

#endif  // ASAPP_PROBLEM_CONNECTION_LAPLACIAN_H_
