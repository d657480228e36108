#include "asapp/geometry/rotation.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>

#include "asapp/common/check.h"

namespace asapp {
namespace {

constexpr double kPi = 3.14159265358979323846;

}  // namespace

Matrix ProjectToSO(const Matrix& M) {
  ASAPP_CHECK(M.rows() == M.cols()) << "ProjectToSO needs a square matrix, got " << M.rows() << "x"
                                    << M.cols();
  Eigen::JacobiSVD<Matrix> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Matrix U = svd.matrixU();
  const Matrix& V = svd.matrixV();
  if ((U * V.transpose()).determinant() < 0) U.col(U.cols() - 1) *= -1.0;
  return U * V.transpose();
}

Matrix ProjectToO(const Matrix& M) {
  ASAPP_CHECK(M.rows() == M.cols()) << "ProjectToO needs a square matrix";
  Eigen::JacobiSVD<Matrix> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();
}

Matrix Rotation2D(double theta) {
  Matrix R(2, 2);
  const double c = std::cos(theta), s = std::sin(theta);
  R << c, -s, s, c;
  return R;
}

double Angle2D(const Matrix& R) {
  ASAPP_CHECK(R.rows() == 2 && R.cols() == 2) << "Angle2D needs a 2x2 matrix";
  // atan2 gives -pi for a negative-zero (or tiny negative) sine, e.g. for -I: map it to +pi.
  const double angle = std::atan2(R(1, 0), R(0, 0));
  return angle == -kPi ? kPi : angle;
}

bool NormalizeQuaternion(const Eigen::Quaterniond& q, Eigen::Quaterniond* unit, double* norm) {
  const Eigen::Vector4d c = q.coeffs();
  if (!c.allFinite()) return false;
  const double squared = c.squaredNorm();
  if (squared >= std::numeric_limits<double>::min() && squared <= std::numeric_limits<double>::max()) {
    // The usual case, computed as Eigen's normalized() does so that results stay bit-identical.
    const double plain = std::sqrt(squared);
    unit->coeffs() = c / plain;
    if (norm != nullptr) *norm = plain;
    return true;
  }
  const double largest = c.cwiseAbs().maxCoeff();
  if (!(largest > 0.0)) return false;
  // The squares overflow or underflow: after dividing by the largest magnitude that component is
  // exactly 1, so the norm of the scaled vector is in [1, 2].
  const Eigen::Vector4d scaled = c / largest;
  const double scaled_norm = scaled.norm();
  unit->coeffs() = scaled / scaled_norm;
  if (norm != nullptr) *norm = largest * scaled_norm;
  return true;
}

Matrix RotationFromQuaternion(const Eigen::Quaterniond& q) {
  Eigen::Quaterniond unit;
  ASAPP_CHECK(NormalizeQuaternion(q, &unit)) << "zero or non-finite quaternion " << q.coeffs().transpose();
  return unit.toRotationMatrix();
}

Eigen::Quaterniond QuaternionFromRotation(const Matrix& R) {
  ASAPP_CHECK(R.rows() == 3 && R.cols() == 3) << "QuaternionFromRotation needs a 3x3 matrix";
  Eigen::Matrix3d R3 = R;
  Eigen::Quaterniond q(R3);
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1.0;
  return q;
}

double GeodesicAngle(const Matrix& R1, const Matrix& R2) {
  ASAPP_CHECK(R1.rows() == R2.rows() && R1.cols() == R2.cols()) << "rotation sizes differ";
  const Matrix D = R1.transpose() * R2;
  if (D.rows() == 2) return std::abs(std::atan2(D(1, 0), D(0, 0)));
  // Robust angle of a 3D rotation: atan2(||axis part||, trace part).
  const double c = 0.5 * (D.trace() - 1.0);
  Eigen::Vector3d w(D(2, 1) - D(1, 2), D(0, 2) - D(2, 0), D(1, 0) - D(0, 1));
  const double s = 0.5 * w.norm();
  return std::atan2(s, std::clamp(c, -1.0, 1.0));
}

}  // namespace asapp
