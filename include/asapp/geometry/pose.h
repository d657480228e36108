/// \file
/// Pose: an element of SE(d), d in {2, 3}, as a rotation matrix and a translation.
///
/// Convention: a pose T = (R, t) maps a point x in its local frame to R x + t in the world frame
/// (T_world_body). Class invariant of a valid pose: R is d x d, R^T R = I, det R = +1, t has d rows.
#ifndef ASAPP_GEOMETRY_POSE_H_
#define ASAPP_GEOMETRY_POSE_H_

#include <vector>

#include "asapp/common/types.h"

namespace asapp {

/// A pose in SE(d) (rotation R, d x d, and translation t, d x 1).
struct Pose {
  Matrix R;  ///< d x d rotation, R^T R = I, det R = 1.
  Vector t;  ///< d x 1 translation.

  /// Identity pose of dimension d.
  static Pose Identity(int d) { return Pose{Matrix::Identity(d, d), Vector::Zero(d)}; }
  int dim() const { return static_cast<int>(t.size()); }
  /// Composition this * other.
  Pose operator*(const Pose& other) const { return Pose{R * other.R, R * other.t + t}; }
  /// Inverse pose.
  Pose Inverse() const { return Pose{R.transpose(), -R.transpose() * t}; }
};

using Poses = std::vector<Pose>;  ///< One pose per vertex, in the graph's index order.

}  // namespace asapp

#endif  // ASAPP_GEOMETRY_POSE_H_
