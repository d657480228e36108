#include "asapp/problem/connection_laplacian.h"

#include <numeric>

#include "asapp/common/check.h"

namespace asapp {

SparseMatrix BuildConnectionLaplacian(int d, const Measurements& ms, const std::vector<Index>& block_of_pose,
                                      Index num_blocks) {
  ASAPP_CHECK(d == 2 || d == 3) << "dimension must be 2 or 3";
  const Index b = d + 1;
  std::vector<Triplet> triplets;
  triplets.reserve(ms.size() * static_cast<std::size_t>(4 * b * b));
  Matrix T = Matrix::Identity(b, b), W = Matrix::Zero(b, b);
  for (const RelativeMeasurement& m : ms) {
    ASAPP_CHECK(m.i < block_of_pose.size() && m.j < block_of_pose.size()) << "edge index out of range";
    const Index bi = block_of_pose[m.i], bj = block_of_pose[m.j];
    ASAPP_CHECK(bi >= 0 && bi < num_blocks && bj >= 0 && bj < num_blocks) << "edge endpoint has no block";
    T.topLeftCorner(d, d) = m.R;
    T.topRightCorner(d, 1) = m.t;
    W.diagonal().head(d).setConstant(m.kappa);
    W(d, d) = m.tau;
    const Matrix TW = T * W;
    const Matrix Qii = TW * T.transpose();
    for (Index r = 0; r < b; ++r) {
      for (Index c = 0; c < b; ++c) {
        triplets.emplace_back(bi * b + r, bi * b + c, Qii(r, c));
        if (W(r, c) != 0.0) triplets.emplace_back(bj * b + r, bj * b + c, W(r, c));
        triplets.emplace_back(bi * b + r, bj * b + c, -TW(r, c));
        triplets.emplace_back(bj * b + c, bi * b + r, -TW(r, c));
      }
    }
  }
  SparseMatrix Q(num_blocks * b, num_blocks * b);
  Q.setFromTriplets(triplets.begin(), triplets.end());
  Q.prune(0.0);
  Q.makeCompressed();
  return Q;
}

SparseMatrix BuildConnectionLaplacian(int d, std::size_t n, const Measurements& ms) {
  std::vector<Index> identity(n);
  std::iota(identity.begin(), identity.end(), Index{0});
  return BuildConnectionLaplacian(d, ms, identity, static_cast<Index>(n));
}

}  // namespace asapp
