#include "asapp/problem/local_problem.h"

#include <algorithm>

#include "asapp/common/check.h"
#include "asapp/geometry/lifted.h"
#include "asapp/problem/connection_laplacian.h"
#include "asapp/problem/lifted_problem.h"

namespace asapp {
namespace {

Matrix GatherBlocks(const Matrix& X, const std::vector<std::size_t>& poses, int d) {
  const Index b = d + 1;
  Matrix out(X.rows(), b * static_cast<Index>(poses.size()));
  for (std::size_t k = 0; k < poses.size(); ++k) {
    ASAPP_CHECK(static_cast<Index>(poses[k] + 1) * b <= X.cols()) << "pose " << poses[k] << " outside X";
    out.middleCols(static_cast<Index>(k) * b, b) = X.middleCols(static_cast<Index>(poses[k]) * b, b);
  }
  return out;
}

}  // namespace

LocalProblem::LocalProblem(const RobotView& view)
    : d_(view.dim),
      n_own_(static_cast<Index>(view.own_poses.size())),
      n_nbr_(static_cast<Index>(view.neighbour_poses.size())),
      own_poses_(view.own_poses),
      neighbour_poses_(view.neighbour_poses) {
  ASAPP_CHECK(n_own_ > 0) << "robot " << view.robot << " owns no poses";
  // Map global indices to local blocks: own first, then neighbours.
  std::size_t max_index = 0;
  for (std::size_t k : own_poses_) max_index = std::max(max_index, k);
  for (std::size_t k : neighbour_poses_) max_index = std::max(max_index, k);
  std::vector<Index> block(max_index + 1, -1);
  for (Index k = 0; k < n_own_; ++k) block[own_poses_[static_cast<std::size_t>(k)]] = k;
  for (Index k = 0; k < n_nbr_; ++k) block[neighbour_poses_[static_cast<std::size_t>(k)]] = n_own_ + k;
  Measurements edges = view.private_edges;
  edges.insert(edges.end(), view.shared_edges.begin(), view.shared_edges.end());
  const SparseMatrix L = BuildConnectionLaplacian(d_, edges, block, n_own_ + n_nbr_);
  const Index b = d_ + 1, na = b * n_own_, ns = b * n_nbr_;
  Q_aa_ = L.topLeftCorner(na, na);
  Q_as_ = L.topRightCorner(na, ns);
  Q_sa_ = L.bottomLeftCorner(ns, na);
  Q_ss_ = L.bottomRightCorner(ns, ns);
  for (SparseMatrix* M : {&Q_aa_, &Q_as_, &Q_sa_, &Q_ss_}) M->makeCompressed();
}

double LocalProblem::Cost(const Matrix& X_a, const Matrix& Xhat_s) const {
  ASAPP_CHECK(X_a.cols() == Q_aa_.rows() && Xhat_s.cols() == Q_ss_.rows()) << "local shape mismatch";
  double cost = (X_a * Q_aa_).cwiseProduct(X_a).sum();
  if (n_nbr_ > 0) {
    cost += 2.0 * (Xhat_s * Q_sa_).cwiseProduct(X_a).sum();
    cost += (Xhat_s * Q_ss_).cwiseProduct(Xhat_s).sum();
  }
  return cost;
}

Matrix LocalProblem::EuclideanGradient(const Matrix& X_a, const Matrix& Xhat_s) const {
  ASAPP_CHECK(X_a.cols() == Q_aa_.rows() && Xhat_s.cols() == Q_ss_.rows()) << "local shape mismatch";
  Matrix G = X_a * Q_aa_;
  if (n_nbr_ > 0) G += Xhat_s * Q_sa_;
  return 2.0 * G;
}

Matrix LocalProblem::RiemannianGradient(const Matrix& X_a, const Matrix& Xhat_s) const {
  return LiftedTangentProjection(X_a, EuclideanGradient(X_a, Xhat_s), d_);
}

Matrix LocalProblem::HessianVectorProduct(const Matrix& X_a, const Matrix& Xhat_s, const Matrix& V) const {
  const Matrix G = EuclideanGradient(X_a, Xhat_s);
  return LiftedTangentProjection(X_a, 2.0 * (V * Q_aa_) - ApplyStiefelCurvature(X_a, G, V, d_), d_);
}

Matrix LocalProblem::ExtractOwn(const Matrix& X_global) const { return GatherBlocks(X_global, own_poses_, d_); }

Matrix LocalProblem::ExtractNeighbours(const Matrix& X_global) const {
  return GatherBlocks(X_global, neighbour_poses_, d_);
}

}  // namespace asapp
