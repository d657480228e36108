#include "asapp/geometry/rounding.h"

#include <Eigen/SVD>

#include "asapp/common/check.h"
#include "asapp/geometry/lifted.h"
#include "asapp/geometry/rotation.h"

namespace asapp {

std::string RoundingName(RoundingMethod method) {
  switch (method) {
    case RoundingMethod::kTopSubspace:
      return "top-subspace";
    case RoundingMethod::kAnchor:
      return "anchor";
  }
  return "unknown";
}

Poses RoundTopSubspace(const Matrix& X, int d, Index anchor) {
  const Index n = NumLiftedPoses(X, d);
  ASAPP_CHECK(anchor >= 0 && anchor < n) << "anchor " << anchor << " out of range";
  // Stack the rotation blocks side by side: r x dn.
  Matrix Ys(X.rows(), d * n);
  for (Index k = 0; k < n; ++k) Ys.middleCols(k * d, d) = X.middleCols(k * (d + 1), d);
  Eigen::JacobiSVD<Matrix> svd(Ys, Eigen::ComputeThinU);
  Matrix Ud = svd.matrixU().leftCols(d);  // r x d
  Matrix T = Ud.transpose() * X;          // d x (d+1)n
  // Fix the reflection: most blocks should have positive determinant.
  Index positive = 0;
  for (Index k = 0; k < n; ++k)
    if (T.middleCols(k * (d + 1), d).determinant() > 0) ++positive;
  if (2 * positive < n) T.row(d - 1) *= -1.0;
  Poses poses = MatrixToPoses(T, d);
  for (Pose& p : poses) p.R = ProjectToSO(p.R);
  // Express in the anchor's frame.
  const Pose inv = poses[static_cast<std::size_t>(anchor)].Inverse();
  for (Pose& p : poses) p = inv * p;
  return poses;
}

Pose RoundPoseWithAnchor(const Matrix& Y_a, const Vector& p_a, const Matrix& Y_i, const Vector& p_i) {
  return Pose{ProjectToSO(Y_a.transpose() * Y_i), Y_a.transpose() * (p_i - p_a)};
}

Poses RoundWithAnchor(const Matrix& X, int d, Index anchor) {
  const Index n = NumLiftedPoses(X, d);
  ASAPP_CHECK(anchor >= 0 && anchor < n) << "anchor " << anchor << " out of range";
  const Index ca = anchor * (d + 1);
  const Matrix Ya = X.middleCols(ca, d);
  const Vector pa = X.col(ca + d);
  Poses poses(static_cast<std::size_t>(n));
  for (Index k = 0; k < n; ++k) {
    const Index c = k * (d + 1);
    poses[static_cast<std::size_t>(k)] = RoundPoseWithAnchor(Ya, pa, X.middleCols(c, d), X.col(c + d));
  }
  return poses;
}

}  // namespace asapp
