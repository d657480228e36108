/// \file
/// The simulated multi-robot scenario of the paper's Fig. 2 (section VI-A): N robots drive
/// lawn-mower (boustrophedon) trajectories side by side on a 3D grid, with odometry along each
/// trajectory and loop closures, inside and across robots, between poses within a radius.
///
/// Geometry. Poses sit on the integer grid scaled by `grid_spacing` (1 m, so consecutive poses are
/// 1 m apart). Robot r owns the slab x in [r L, (r+1) L - 1] (L = `row_length`), y in
/// [0, `rows_per_layer` - 1], z = 0, 1, ...: it sweeps a layer row by row (rows along x, direction
/// alternating), climbs one cell, and sweeps the next layer in the reverse order, until it has
/// `poses_per_robot` poses (the last layer may be partial). The last column of robot r is 1 cell
/// from the first column of robot r+1, so neighbouring robots see each other. Orientation: the
/// body x axis points along the step to the next pose (the last pose keeps the previous heading);
/// vertical steps keep the heading, so every true rotation is a yaw Rz(psi), psi in {0, 90, 180, 270} deg.
///
/// Edges. Odometry (k, k+1) along each robot's trajectory; every pair of non-consecutive poses
/// (same robot, or two robots) whose true positions are within `loop_closure_radius` is a
/// candidate loop closure, kept with probability `loop_closure_probability` (one draw per
/// candidate, candidates in ascending (i, j) order). With `ensure_connected`, two neighbouring
/// robots that got no inter-robot closure keep their first candidate, so the graph is connected.
///
/// Noise (SE-Sync's generative model, Rosen et al. IJRR 2019, eq. (9)): for the true relative pose
/// (R_ij, t_ij) = T_i^{-1} T_j, the measurement is
///   Rtilde = R_ij R_eps,  R_eps ~ Langevin(I, kappa) on SO(3) (density ∝ exp(kappa tr R_eps)),
///   ttilde = t_ij + t_eps, t_eps ~ N(0, sigma_t^2 I3),
/// with kappa = 1 / (2 sigma_R^2), tau = 1 / sigma_t^2 (sigma_R = `rotation_noise_deg` in radians).
/// For small noise R_eps = exp(w^) with w ≈ N(0, sigma_R^2 I3), i.e. sigma_R is the standard
/// deviation per rotation axis and the RMS angle is about sqrt(3) sigma_R. The edges carry these
/// kappa and tau, so the g2o writer's information matrix is diag((1/sigma_t^2) I3, (1/sigma_R^2) I3)
/// and the reader's formulas (g2o_io.h) give back kappa and tau.
///
/// Randomness: one std::mt19937_64 seeded with `seed`; uniforms and normals are derived from its
/// raw 64-bit outputs by code in this module (not by std:: distributions, whose algorithms vary
/// between standard libraries), so a seed gives the same graph everywhere, byte for byte in g2o.
/// Draw order: all loop-closure coin flips first, then the noise of each edge in edge order, so
/// changing only the noise levels keeps the same edges.
#ifndef ASAPP_GRAPH_SIMULATION_H_
#define ASAPP_GRAPH_SIMULATION_H_

#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <random>
#include <string>

#include "asapp/graph/pose_graph.h"

namespace asapp {

/// Parameters of the simulated scenario (defaults: the paper's Fig. 2 setup).
struct SimulationOptions {
  int robots = 5;                          ///< Number of robots N (1..26, keys 'a'..'z').
  int poses_per_robot = 100;               ///< Poses on each robot's trajectory (>= 2).
  double grid_spacing = 1.0;               ///< Distance between neighbouring grid cells (m).
  int row_length = 5;                      ///< Poses per straight lawn-mower row (slab width in x).
  int rows_per_layer = 5;                  ///< Rows per horizontal layer (slab depth in y).
  double loop_closure_probability = 0.3;   ///< Probability of keeping each candidate loop closure.
  double loop_closure_radius = 1.0;        ///< Candidates: non-consecutive poses this close (m).
  double rotation_noise_deg = 2.0;         ///< sigma_R: per-axis std of the Langevin rotation noise (deg).
  double translation_noise_m = 0.05;       ///< sigma_t: per-axis std of the Gaussian translation noise (m).
  bool ensure_connected = true;            ///< Force one closure between neighbours that got none.
  std::uint64_t seed = 1;                  ///< Seed of the one std::mt19937_64 behind every draw.

  /// False (with the reason in `error`, if non-null) when a field is out of range.
  bool IsValid(std::string* error) const;
};

/// Prints every field as `name = value`, one per line.
std::ostream& operator<<(std::ostream& out, const SimulationOptions& options);

/// A simulated multi-robot pose graph and its ground truth.
struct SimulatedScenario {
  PoseGraph graph;     ///< Measurements; ids are symbol keys ('a' + robot, pose index); no initial estimate.
  Poses ground_truth;  ///< True poses in the world frame, in the graph's index order.
  std::size_t odometry_edges = 0;              ///< robots * (poses_per_robot - 1).
  std::size_t intra_robot_loop_closures = 0;   ///< Loop closures inside one robot.
  std::size_t inter_robot_loop_closures = 0;   ///< Loop closures between two robots.
  std::size_t forced_loop_closures = 0;        ///< Of those, kept by `ensure_connected` (not drawn).
};

/// Simulates the scenario described in the file comment. Throws InvalidInput when
/// `options.IsValid` fails. Pose k of robot r has index r * poses_per_robot + k and id
/// MakeSymbolKey('a' + r, k). Edges: all odometry (robot by robot), then loop closures (i < j)
/// in ascending (i, j) order.
SimulatedScenario SimulateScenario(const SimulationOptions& options);

/// kappa = 1 / (2 sigma^2): the Langevin concentration whose small-noise limit has per-axis
/// standard deviation sigma (radians).
double LangevinConcentration(double sigma_rad);

/// One draw from the isotropic Langevin distribution on SO(3), density ∝ exp(kappa tr R) w.r.t.
/// the Haar measure (kappa > 0). Exact rejection sampler: in axis-angle form the axis is uniform on
/// the sphere and the angle has density h(theta) ∝ (1 - cos theta) exp(-2 kappa (1 - cos theta)) on
/// [0, pi]. Proposal: w ~ N(0, I3 / (2c)) with c = 4 kappa / pi^2, rejected when |w| > pi (its
/// angle density is ∝ theta^2 exp(-c theta^2), its axis w/|w| uniform); accept with probability
///   a(theta) = [2 (1 - cos theta) / theta^2] * exp(c theta^2 - 2 kappa (1 - cos theta)).
/// Both factors are <= 1 because 2 theta^2 / pi^2 <= 1 - cos theta <= theta^2 / 2 on [0, pi], so
/// h / proposal is bounded and the accepted angles follow h exactly; R = exp(w^). For small noise
/// about (c / kappa)^{3/2} = (2 / pi)^3 ≈ 26% of proposals are accepted.
Matrix SampleIsotropicLangevin(double kappa, std::mt19937_64& rng);

}  // namespace asapp

#endif  // ASAPP_GRAPH_SIMULATION_H_
