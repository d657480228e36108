/// \file
/// The Stiefel manifold St(d, r) = { Y in R^{r x d} : Y^T Y = I_d }, r >= d, with the metric
/// induced by the Frobenius inner product of R^{r x d}.
///
/// - Tangent space at Y: { V : Y^T V + V^T Y = 0 }.
/// - Orthogonal projection onto it: Proj_Y(V) = V - Y sym(Y^T V), sym(A) = (A + A^T)/2.
/// - Retraction: polar, Retr_Y(V) = U W^T from the thin SVD Y + V = U S W^T (a second-order
///   retraction; it equals the projection of Y + V onto St(d, r)).
/// All functions take and return dense r x d matrices.
#ifndef ASAPP_GEOMETRY_STIEFEL_H_
#define ASAPP_GEOMETRY_STIEFEL_H_

#include <random>

#include "asapp/common/types.h"

namespace asapp {

/// Nearest point of St(d, r) to the full-column-rank r x d matrix M (its polar factor).
Matrix ProjectToStiefel(const Matrix& M);

/// Orthogonal projection of V (r x d) onto the tangent space at Y in St(d, r).
Matrix StiefelTangentProjection(const Matrix& Y, const Matrix& V);

/// Polar retraction of the tangent vector V at Y.
Matrix StiefelRetraction(const Matrix& Y, const Matrix& V);

/// A random point of St(d, r): polar factor of a standard Gaussian r x d matrix.
Matrix RandomStiefel(int r, int d, std::mt19937& rng);

/// max |Y^T Y - I| entry; zero (to rounding) for a point of St(d, r).
double StiefelError(const Matrix& Y);

}  // namespace asapp

#endif  // ASAPP_GEOMETRY_STIEFEL_H_
