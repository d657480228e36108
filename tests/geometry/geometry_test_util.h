// Random draws and small comparisons shared by the geometry and problem tests. Every draw takes
// the caller's seeded std::mt19937, so a failing trial is reproduced by its seed.
#ifndef ASAPP_TESTS_GEOMETRY_GEOMETRY_TEST_UTIL_H_
#define ASAPP_TESTS_GEOMETRY_GEOMETRY_TEST_UTIL_H_

#include <Eigen/Geometry>
#include <algorithm>
#include <random>
#include <string>

#include "asapp/common/types.h"
#include "asapp/geometry/pose.h"
#include "asapp/geometry/rotation.h"

namespace asapp::testing {

/// A rows x cols matrix of independent standard normal entries.
inline Matrix GaussianMatrix(Index rows, Index cols, std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Matrix M(rows, cols);
  for (Index j = 0; j < cols; ++j)
    for (Index i = 0; i < rows; ++i) M(i, j) = normal(rng);
  return M;
}

/// A random rotation of SO(d) (nearest rotation to a Gaussian matrix).
inline Matrix RandomRotation(int d, std::mt19937& rng) { return ProjectToSO(GaussianMatrix(d, d, rng)); }

/// A random orthogonal r x r matrix; its determinant may be -1.
inline Matrix RandomOrthogonal(int r, std::mt19937& rng) { return ProjectToO(GaussianMatrix(r, r, rng)); }

/// The d x d rotation exp(skew(w)) for a rotation vector w (d(d-1)/2 entries: 1 in 2D, 3 in 3D).
inline Matrix RotationFromVector(const Vector& w) {
  if (w.size() == 1) return Rotation2D(w(0));
  const Eigen::Vector3d axis = w.head<3>();
  const double angle = axis.norm();
  if (angle == 0.0) return Matrix::Identity(3, 3);
  return Eigen::AngleAxisd(angle, axis / angle).toRotationMatrix();
}

/// A rotation by a Gaussian rotation vector with per-axis standard deviation `sigma` (radians).
inline Matrix SmallRandomRotation(int d, double sigma, std::mt19937& rng) {
  return RotationFromVector(sigma * GaussianMatrix(d == 2 ? 1 : 3, 1, rng).col(0));
}

/// A random pose: random rotation, Gaussian translation with standard deviation `scale`.
inline Pose RandomPose(int d, std::mt19937& rng, double scale = 1.0) {
  return Pose{RandomRotation(d, rng), scale * GaussianMatrix(d, 1, rng).col(0)};
}

/// `n` random poses.
inline Poses RandomPoses(int d, std::size_t n, std::mt19937& rng, double scale = 1.0) {
  Poses poses;
  for (std::size_t k = 0; k < n; ++k) poses.push_back(RandomPose(d, rng, scale));
  return poses;
}

/// A random tangent vector of St(d, r) at Y built without any projection routine:
/// Y Omega + (I - Y Y^T) B with Omega skew and B Gaussian (every tangent vector has this form).
inline Matrix RandomStiefelTangentByConstruction(const Matrix& Y, std::mt19937& rng) {
  const Index r = Y.rows(), d = Y.cols();
  const Matrix A = GaussianMatrix(d, d, rng);
  return Y * (A - A.transpose()) + (Matrix::Identity(r, r) - Y * Y.transpose()) * GaussianMatrix(r, d, rng);
}

/// The same for a lifted point (r x (d+1)n): per block as above, Gaussian p columns.
inline Matrix RandomLiftedTangentByConstruction(const Matrix& X, int d, std::mt19937& rng) {
  Matrix V = GaussianMatrix(X.rows(), X.cols(), rng);
  for (Index c = 0; c < X.cols(); c += d + 1) V.middleCols(c, d) = RandomStiefelTangentByConstruction(X.middleCols(c, d), rng);
  return V;
}

/// Frobenius inner product <A, B> = tr(A^T B).
inline double Inner(const Matrix& A, const Matrix& B) { return A.cwiseProduct(B).sum(); }

/// The text shown by SCOPED_TRACE for a seeded trial.
inline std::string SeedLabel(unsigned seed) { return "seed " + std::to_string(seed); }

/// Largest distance max(||R_a - R_b||_F, ||t_a - t_b||) between corresponding poses.
inline double MaxPoseDifference(const Poses& a, const Poses& b) {
  double worst = 0.0;
  for (std::size_t k = 0; k < a.size() && k < b.size(); ++k) {
    worst = std::max(worst, (a[k].R - b[k].R).norm());
    worst = std::max(worst, (a[k].t - b[k].t).norm());
  }
  return worst;
}

}  // namespace asapp::testing

#endif  // ASAPP_TESTS_GEOMETRY_GEOMETRY_TEST_UTIL_H_
