/// \file
/// Lifted iterates of the rank-r relaxation (P2): X = [Y_1 p_1 ... Y_n p_n], r x (d+1)n, with
/// Y_k in St(d, r) and p_k in R^r (the paper's eq. (5)-(6)).
///
/// The manifold is (St(d, r) x R^r)^n with the product Frobenius metric: the tangent projection
/// and the retraction act on each Y block as in stiefel.h and leave the p columns unchanged
/// (retraction of p is p + v). Block k occupies columns [k(d+1), (k+1)(d+1)).
#ifndef ASAPP_GEOMETRY_LIFTED_H_
#define ASAPP_GEOMETRY_LIFTED_H_

#include <random>

#include "asapp/common/types.h"
#include "asapp/geometry/pose.h"

namespace asapp {

/// Number of poses in a lifted matrix with (d+1)n columns.
inline Index NumLiftedPoses(const Matrix& X, int d) { return X.cols() / (d + 1); }

/// Tangent projection of V at X, block by block (r x (d+1)n each).
Matrix LiftedTangentProjection(const Matrix& X, const Matrix& V, int d);

/// Retraction of the tangent vector V at X: polar on the Y blocks, addition on the p columns.
Matrix LiftedRetraction(const Matrix& X, const Matrix& V, int d);

/// In place, allocation-free tangent projection for hot loops: V <- Proj_X(V).
void LiftedTangentProjectionInPlace(const Matrix& X, Matrix* V, int d);

/// In place, allocation-free retraction for hot loops: X <- Retr_X(scale * V), V tangent at X.
/// Polar factor computed as M (M^T M)^{-1/2} with M = Y + scale V_Y (d x d eigendecomposition).
void LiftedRetractionInPlace(Matrix* X, const Matrix& V, double scale, int d);

/// Projects every Y block of an arbitrary r x (d+1)n matrix onto St(d, r) (p columns kept).
Matrix ProjectToLifted(const Matrix& M, int d);

/// Largest StiefelError over the Y blocks of X.
double LiftedStiefelError(const Matrix& X, int d);

/// A random lifted point: random Stiefel blocks, Gaussian translations.
Matrix RandomLiftedPoint(int r, int d, Index n, std::mt19937& rng);

/// A random tangent vector at X (Gaussian, projected).
Matrix RandomLiftedTangent(const Matrix& X, int d, std::mt19937& rng);

/// Lifts SE(d) poses with the common r x d lift L in St(d, r): Y_k = L R_k, p_k = L t_k.
Matrix LiftPoses(const Poses& poses, const Matrix& lift);

/// The d x (d+1)n matrix [R_1 t_1 ... R_n t_n] of SE(d) poses (the lift with r = d, L = I).
Matrix PosesToMatrix(const Poses& poses);

/// Inverse of PosesToMatrix for a d x (d+1)n matrix (blocks copied as they are, not projected).
Poses MatrixToPoses(const Matrix& T, int d);

/// A random point of St(d, r) to use as the common lift, seeded.
Matrix RandomLift(int r, int d, std::mt19937& rng);

}  // namespace asapp

#endif  // ASAPP_GEOMETRY_LIFTED_H_
