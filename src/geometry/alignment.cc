#include "asapp/geometry/alignment.h"

#include <Eigen/SVD>
#include <cmath>

#include "asapp/common/check.h"
#include "asapp/geometry/rotation.h"

namespace asapp {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

}  // namespace

Pose AlignTrajectories(const Poses& estimate, const Poses& reference) {
  ASAPP_CHECK(!estimate.empty() && estimate.size() == reference.size())
      << "trajectories differ in length: " << estimate.size() << " vs " << reference.size();
  const int d = estimate.front().dim();
  const double n = static_cast<double>(estimate.size());
  Vector mu_e = Vector::Zero(d), mu_r = Vector::Zero(d);
  for (std::size_t i = 0; i < estimate.size(); ++i) {
    mu_e += estimate[i].t;
    mu_r += reference[i].t;
  }
  mu_e /= n;
  mu_r /= n;
  Matrix H = Matrix::Zero(d, d);  // sum (t_ref - mu_r)(t_est - mu_e)^T
  for (std::size_t i = 0; i < estimate.size(); ++i)
    H += (reference[i].t - mu_r) * (estimate[i].t - mu_e).transpose();
  Eigen::JacobiSVD<Matrix> svd(H);
  const Vector s = svd.singularValues();
  // Positions fix the rotation when H has rank >= d-1 (in 3D the third axis follows from det = 1).
  const double scale = s.size() > 0 ? s(0) : 0.0;
  const bool positions_fix_rotation = scale > 1e-12 && s(d - 2) > 1e-9 * scale;
  Matrix R;
  if (positions_fix_rotation) {
    R = ProjectToSO(H);
  } else {
    Matrix M = Matrix::Zero(d, d);
    for (std::size_t i = 0; i < estimate.size(); ++i) M += reference[i].R * estimate[i].R.transpose();
    R = ProjectToSO(M);
  }
  return Pose{R, mu_r - R * mu_e};
}

TrajectoryErrors ComputeTrajectoryErrors(const Poses& estimate, const Poses& reference) {
  TrajectoryErrors errors;
  errors.alignment = AlignTrajectories(estimate, reference);
  double rot_sq = 0.0, trans_sq = 0.0;
  for (std::size_t i = 0; i < estimate.size(); ++i) {
    const Pose aligned = errors.alignment * estimate[i];
    const double angle = GeodesicAngle(reference[i].R, aligned.R);
    rot_sq += angle * angle;
    trans_sq += (reference[i].t - aligned.t).squaredNorm();
  }
  const double n = static_cast<double>(estimate.size());
  errors.rotation_rmse_deg = std::sqrt(rot_sq / n) * kRadToDeg;
  errors.translation_rmse_m = std::sqrt(trans_sq / n);
  return errors;
}

}  // namespace asapp
