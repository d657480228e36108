// Private to src/solver: one robot's coarse vectors, the coarse level of the refinement's and the
// certificate's two-level preconditioners (asapp/solver/team_objective.h, robot_objective.h,
// robot_certificate.h; docs/REFINEMENT.md "Coarse level").
//
// The raw vectors are the robot's rigid lifted motions, each weighted pose by pose: for weight
// function w_l (l < levels) and row i < r, B_(l,i) has w_l(k) X_a(i, block k) at pose k (a row of
// X_a: a rotation or stretch of the whole block), and B_(l,r) has w_l(k) in pose k's translation
// column (a translation). The weights are hat functions along the robot's own pose order: with
// s_k running from -1 to 1 over its poses and nodes s_j = -1 + 2j / (levels - 1), w_j(k) =
// max(0, 1 - |s_k - s_j| (levels - 1) / 2); one level is the constant 1 (rigid motions only).
// Hats span piecewise-linear bends of the trajectory; they keep each pose in at most two
// weights, so the coarse operations cost O(poses) rather than O(poses x vectors).
//
// Each level's r + 1 vectors are first orthonormalized among themselves (dependent ones dropped:
// a straight trajectory's rows), then U = R B, orthonormal rows spanning all of B's (R from the
// eigenvectors of the small Gram matrix B B^T, as well conditioned as the hats' overlaps, so
// products in B's coordinates lose no accuracy; directions below 1e-6 of the largest singular
// value dropped).
// Coefficients (V U^T) and corrections (E U) take one product per level over its hat's support
// (each column is in at most two), then one with R.
#ifndef ASAPP_SRC_SOLVER_COARSE_SPACE_H_
#define ASAPP_SRC_SOLVER_COARSE_SPACE_H_

#include <vector>

#include "asapp/common/types.h"

namespace asapp {
namespace internal {

/// One robot's coarse vectors (see file comment). Copyable; empty until Build.
class CoarseSpace {
 public:
  /// Builds the vectors at X_a (r x (d+1) n) with `levels` hat weights (at least one).
  void Build(const Matrix& X_a, int d, int levels);

  /// Number of coarse vectors (rows of U).
  Index size() const { return R_.rows(); }
  /// U itself (size() x (d+1) n), formed on each call (R B).
  Matrix dense() const { return R_ * B_; }
  /// The raw vectors B (at most levels (r + 1) rows) and the orthonormalizing R (U = R B): Galerkin
  /// products work in B's coordinates, where each column is in at most two levels.
  const Matrix& raw() const { return B_; }
  const Matrix& transform() const { return R_; }

  /// *C = V U^T for V with any number of rows p and this robot's columns: p x size().
  void Coefficients(const Eigen::Ref<const Matrix>& V, Matrix* C) const;
  /// out += E U for E of size p x size() (out p x (d+1) n, e.g. a robot's columns of a team vector).
  void AddCorrection(const Eigen::Ref<const Matrix>& E, Eigen::Ref<Matrix> out) const;

 private:
  int d_ = 0;
  Index n_ = 0;
  // Level l's raw vectors (orthonormalized within the level) on the columns where its weight is
  // non-zero (a hat's support is a run of consecutive poses): B's rows offset_[l] onward,
  // columns first_[l] onward.
  std::vector<Matrix> support_;
  std::vector<Index> first_, offset_;
  Matrix B_;  // the raw vectors, at most levels (r + 1) rows
  Matrix R_;  // size() x B_.rows()
};

}  // namespace internal
}  // namespace asapp

#endif  // ASAPP_SRC_SOLVER_COARSE_SPACE_H_
