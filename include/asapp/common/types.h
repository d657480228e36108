/// \file
/// Common numeric types of asapp.
///
/// All matrices are dynamic-size Eigen types in double precision, column-major. A lifted iterate
/// X is stored as one r x (d+1)n matrix [Y_1 p_1 ... Y_n p_n] (docs/DESIGN.md, eq. (5) of the paper):
/// columns k(d+1) .. k(d+1)+d-1 hold the Stiefel block Y_k (r x d), column k(d+1)+d holds p_k.
#ifndef ASAPP_COMMON_TYPES_H_
#define ASAPP_COMMON_TYPES_H_

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <cstddef>
#include <cstdint>

namespace asapp {

using Matrix = Eigen::MatrixXd;              ///< Dense dynamic matrix.
using Vector = Eigen::VectorXd;              ///< Dense dynamic column vector.
using SparseMatrix = Eigen::SparseMatrix<double>;  ///< Column-major sparse matrix.
using Triplet = Eigen::Triplet<double>;      ///< Entry used to assemble a SparseMatrix.
using Index = Eigen::Index;                  ///< Signed index type used by Eigen.

}  // namespace asapp

#endif  // ASAPP_COMMON_TYPES_H_
