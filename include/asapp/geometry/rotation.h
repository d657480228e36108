/// \file
/// SO(d) helpers: projection onto SO(d), 2D angles, unit quaternions, geodesic distance.
///
/// Quaternions follow g2o's order (qx, qy, qz, qw) and Hamilton convention (Eigen's).
#ifndef ASAPP_GEOMETRY_ROTATION_H_
#define ASAPP_GEOMETRY_ROTATION_H_

#include <Eigen/Geometry>

#include "asapp/common/types.h"

namespace asapp {

/// Nearest rotation to the square matrix M in the Frobenius norm: U diag(1,..,1,det(UV^T)) V^T.
Matrix ProjectToSO(const Matrix& M);

/// Nearest orthogonal matrix (polar factor U V^T) of the square matrix M.
Matrix ProjectToO(const Matrix& M);

/// The 2 x 2 rotation by angle theta (radians).
Matrix Rotation2D(double theta);

/// The angle of a 2 x 2 rotation in (-pi, pi].
double Angle2D(const Matrix& R);

/// Scales q to unit length without overflow or underflow: when the sum of squares would leave the
/// normal double range, the components are divided by the largest magnitude first, so any finite
/// q works (components near 1e308 or denormal ones); otherwise the result is Eigen's normalized().
/// Returns false, leaving *unit alone, when q is zero or has a non-finite component. When `norm`
/// is given it receives |q| (inf if |q| itself is beyond the double range).
bool NormalizeQuaternion(const Eigen::Quaterniond& q, Eigen::Quaterniond* unit, double* norm = nullptr);

/// The 3 x 3 rotation of the quaternion q, normalised with NormalizeQuaternion (q must be finite
/// and non-zero: input is checked by the caller, e.g. the g2o reader).
Matrix RotationFromQuaternion(const Eigen::Quaterniond& q);

/// The unit quaternion (w >= 0) of a 3 x 3 rotation.
Eigen::Quaterniond QuaternionFromRotation(const Matrix& R);

/// Geodesic angle (radians) between two rotations of the same dimension: angle of R1^T R2.
double GeodesicAngle(const Matrix& R1, const Matrix& R2);

}  // namespace asapp

#endif  // ASAPP_GEOMETRY_ROTATION_H_
