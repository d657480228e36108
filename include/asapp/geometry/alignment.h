/// \file
/// Trajectory errors after the best rigid alignment (docs/INTERFACES.md "RMSEs against a reference").
///
/// The alignment T in SE(d) minimises sum_i ||R t_i + t - t_ref_i||^2 over the positions
/// (Kabsch/Umeyama without scale, the convention of evo). When the positions do not fix a
/// rotation (fewer than two distinct points, or all collinear in 3D), the rotation is instead
/// the chordal mean Proj_SO(sum_i R_ref_i R_i^T), which is exact for equal trajectories.
/// Rotation error: geodesic angle between R_ref_i and R R_i, in degrees.
#ifndef ASAPP_GEOMETRY_ALIGNMENT_H_
#define ASAPP_GEOMETRY_ALIGNMENT_H_

#include "asapp/geometry/pose.h"

namespace asapp {

/// Errors of an estimate against a reference trajectory of the same length and dimension.
struct TrajectoryErrors {
  double rotation_rmse_deg = 0.0;    ///< RMS geodesic angle, degrees.
  double translation_rmse_m = 0.0;   ///< RMS position error, metres (input units).
  Pose alignment;                    ///< T_reference_estimate applied to the estimate.
};

/// The rigid transform that best maps `estimate` onto `reference` (see file comment).
Pose AlignTrajectories(const Poses& estimate, const Poses& reference);

/// RMSEs of `estimate` against `reference` after AlignTrajectories. Sizes must match.
TrajectoryErrors ComputeTrajectoryErrors(const Poses& estimate, const Poses& reference);

}  // namespace asapp

#endif  // ASAPP_GEOMETRY_ALIGNMENT_H_
