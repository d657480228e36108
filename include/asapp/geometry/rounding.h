/// \file
/// Rounding a lifted iterate X (r x (d+1)n) to SE(d) poses (docs/INTERFACES.md "Rounding").
///
/// Both methods are exact when X has rank d, i.e. when X = L [R_1 t_1 ... R_n t_n] up to an
/// orthogonal r x r transform: they then return the poses up to one global SE(d) transform.
/// Both return poses expressed in the frame of an anchor pose, which becomes the identity.
#ifndef ASAPP_GEOMETRY_ROUNDING_H_
#define ASAPP_GEOMETRY_ROUNDING_H_

#include <string>

#include "asapp/common/types.h"
#include "asapp/geometry/pose.h"

namespace asapp {

/// Which rounding produced an estimate; names as written to summary.json.
enum class RoundingMethod {
  kTopSubspace,  ///< centralized: top-d left singular subspace of [Y_1 ... Y_n]
  kAnchor,       ///< distributed: shared anchor pose Y_a, R_i = Proj_SO(Y_a^T Y_i)
};

/// "top-subspace" or "anchor".
std::string RoundingName(RoundingMethod method);

/// Centralized rounding (SE-Sync's): U_d^T X with U_d the top-d left singular vectors of the
/// stacked rotation blocks, the sign of one axis flipped if most blocks have det < 0, every block
/// projected to SO(d). The result is re-expressed so that pose `anchor` is the identity.
Poses RoundTopSubspace(const Matrix& X, int d, Index anchor = 0);

/// Distributed rounding with the anchor pose a: R_i = Proj_SO(d)(Y_a^T Y_i), t_i = Y_a^T (p_i - p_a).
/// Needs only Y_a and p_a besides each robot's own blocks.
Poses RoundWithAnchor(const Matrix& X, int d, Index anchor = 0);

/// Rounds one pose with an explicit anchor block (Y_a, p_a): what a single robot computes.
Pose RoundPoseWithAnchor(const Matrix& Y_a, const Vector& p_a, const Matrix& Y_i, const Vector& p_i);

}  // namespace asapp

#endif  // ASAPP_GEOMETRY_ROUNDING_H_
