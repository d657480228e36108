/// \file
/// DistributedChordal: one robot's part of the two-stage distributed chordal initialisation
/// (Choudhary et al.): the team solves the chordal relaxation of the whole graph by block Jacobi
/// iterations, one block per robot, exchanging only separator values.
///
/// Start: the robot's spanning-tree estimate (its own trajectory joined to robot 0's frame through
/// a shared closure), not its own local frame: from frames that disagree each block bends towards
/// its neighbours' wrong boundary values, and block Jacobi converges slowly on chain-like
/// partitions (docs/DESIGN.md "Initialisation").
///
/// Stage 1 (rotations): minimise sum kappa ||R_j - R_i Rtilde_ij||_F^2 over unconstrained d x d
///   matrices, robot 0's first pose fixed at the identity (the team frame). Robot a minimises over
///   its own rotations with the neighbours' latest values fixed: W = -B H^-1, with H (its block of
///   the rotation connection Laplacian, factorized once) and B (the linear term of its shared
///   edges and of the anchor). Then every rotation is projected to SO(d).
/// Stage 2 (translations): with rotations fixed, minimise sum tau ||t_j - t_i - R_i ttilde_ij||^2,
///   again by block Jacobi, T = -C L^-1 with L the robot's weighted graph Laplacian block.
///
/// Block Jacobi converges here: for the team's matrix A with block diagonal D, 2D - A is the same
/// kind of Laplacian with the shared edges' signs flipped, positive definite once the anchor is
/// fixed and the graph connected. Each robot steps when a neighbour's values changed, counts a
/// stage as converged after `stable_checks` steps in a row whose rms change is below the tolerance
/// (rotation entries; translations relative to the typical odometry step), enters stage 2 when
/// its rotations converged, uses a neighbour's translations only once that neighbour is in stage 2
/// too, and is finished when its translations converged (or a stage hit max_iterations).
///
/// Krylov mode (executors that can sum scalars over the team, e.g. the in-process rounds): the
/// same two systems, each solved by conjugate gradients with this block-Jacobi preconditioner
/// (M = the robots' own blocks, the factor above). Per iteration a robot needs its neighbours'
/// separator values of the search direction (one exchange) and the team's sums of two local
/// inner products (two reductions); it stops on the relative residual, not on a round cap
/// (agent/chordal_krylov.h drives it; docs/DESIGN.md "Initialisation").
///
/// Messages: SeparatorMessage with phase kChordalRotations or kChordalFinal (rotations final) and
/// values [R t] per separator in the top d rows of an r-row block (the rest zero), so every
/// transport moves them like any separator message. A finished robot's lifted (kLifted) values
/// count as final kChordalFinal values (through the lift).
#ifndef ASAPP_AGENT_DISTRIBUTED_CHORDAL_H_
#define ASAPP_AGENT_DISTRIBUTED_CHORDAL_H_

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "asapp/geometry/pose.h"
#include "asapp/graph/partition.h"
#include "asapp/solver/sparse_cholesky.h"
#include "asapp/transport/messages.h"

namespace asapp {

/// Tolerances of the distributed chordal initialisation.
struct ChordalOptions {
  double rotation_tol = 1e-6;     ///< rms change of rotation entries per step
  double translation_tol = 1e-6;  ///< rms change of translations per step, in typical odometry steps
  int stable_checks = 3;          ///< consecutive steps below the tolerance
  int max_iterations = 2000;      ///< per stage: then it moves on anyway
  /// Seconds from the first Jacobi step (on the caller's clock) after which the robot finishes
  /// with what it has (Agent::InitStep calls Finish). Each step waits for a neighbour's new
  /// values, so over a network every step costs a message delay and the stages need a bound
  /// (docs/DEFAULTS.md "The initialisation"). Process executors set a share of the time limit
  /// (MakeAgentOptions).
  double max_seconds = std::numeric_limits<double>::infinity();
};

/// See file comment.
class DistributedChordal {
 public:
  /// `start`: own poses in the robot's own frame (initial Jacobi values).
  DistributedChordal(const RobotView& view, const Poses& start, const ChordalOptions& options = {});
  DistributedChordal(const DistributedChordal&) = delete;  // edges_ point into view_
  DistributedChordal& operator=(const DistributedChordal&) = delete;

  /// Builds and factorizes the two local systems. False with a message on failure.
  bool Initialize(std::string* error);
  /// Starts (again) from `start`, own poses already in the team frame (the agent gives its
  /// spanning-tree estimate: Jacobi then only has to remove what the tree got wrong).
  void Restart(const Poses& start);

  /// A neighbour's values: `values` is d x (d+1)k, [R t] per pose of `poses` (view indices);
  /// `phase`: kChordalRotations or kChordalFinal (its rotations are final). Older sequences are ignored.
  void OnValues(int robot, std::uint64_t sequence, SeparatorPhase phase, const std::vector<std::uint64_t>& poses,
                const Matrix& values);

  /// One Jacobi step of the current stage when a neighbour's values changed since the last one (or
  /// on the first call). True when the robot's values changed (worth publishing).
  bool Step();

  bool finished() const { return stage_ == 3; }
  /// Ends the initialisation now: rotations still being solved are projected to SO(d) and the
  /// translations kept as they are (the optimisation starts from that).
  void Finish();
  /// 1 or 2 while running (the phase of outgoing messages), 3 when finished.
  int stage() const { return stage_; }
  /// Separator values for a message of r rows (see file comment); sets phase, d, r, poses, values.
  void FillMessage(int r, SeparatorMessage* message) const;
  /// Own poses in the team frame (rotations projected), view.own_poses order.
  Poses Estimate() const;
  int iterations() const { return iterations_; }

  /// Krylov mode (see file comment). The current stage's vectors: kValues the estimate x,
  /// kDirection the search direction p. KrylovSeparators gives this robot's separator values
  /// (d x (d+1)k, [R t] per separator as in FillMessage; the anchor's direction is zero);
  /// KrylovNeighbour takes a neighbour's (poses: view indices).
  enum class KrylovVector { kValues, kDirection };
  Matrix KrylovSeparators(KrylovVector which) const;
  void KrylovNeighbour(int robot, const std::vector<std::uint64_t>& poses, const Matrix& values, KrylovVector which);
  /// Local parts of the team's sums: <r, z> (z = M^-1 r) and <r, r>.
  struct KrylovSums {
    double rz = 0.0, rr = 0.0;
  };
  /// Starts the stage: r = b - A x (neighbours' values needed), z = M^-1 r, p = z.
  KrylovSums KrylovStart();
  /// q = A p (neighbours' directions needed); returns the local <p, q>.
  double KrylovProduct();
  /// x += alpha p, r -= alpha q, z = M^-1 r.
  KrylovSums KrylovUpdate(double alpha);
  /// p = z + beta p.
  void KrylovDirection(double beta);
  /// Ends the stage: after the rotations they are projected to SO(d) and the translations start;
  /// after the translations the robot is finished.
  void KrylovEndStage();

 private:
  struct End {         // one end of a measurement
    int unknown = -1;  // slot among the unknowns, or
    int neighbour = -1;  // slot among view.neighbour_poses, or neither: the anchor (identity)
  };
  struct Edge {
    End i, j;
    const RelativeMeasurement* m;
  };
  bool InputsReady(int min_phase) const;
  Matrix FixedRotation(const End& e) const;
  Vector FixedTranslation(const End& e) const;
  Matrix RotationOf(const End& e) const;
  /// B of the rotation stage for neighbour rotations `nbr` (d x dm); with_constants adds the
  /// anchor's terms (else only the part linear in `nbr`).
  Matrix RotationAffine(const Matrix& nbr, bool with_constants) const;
  /// C of the translation stage for neighbour translations `nbr` (d x m); with_constants adds the
  /// rotation and anchor terms.
  Matrix TranslationAffine(const Matrix& nbr, bool with_constants) const;
  void RotationStep();
  void TranslationStep();
  /// The stage's unknowns (W_ or T_), matrix (H_ or L_) and factor.
  Matrix& StageValues() { return stage_ == 1 ? W_ : T_; }
  const SparseMatrix& StageMatrix() const { return stage_ == 1 ? H_ : L_; }
  const SparseCholesky& StageFactor() const { return stage_ == 1 ? rotation_factor_ : translation_factor_; }

  RobotView view_;
  ChordalOptions options_;
  int d_;
  double scale_;
  std::vector<int> unknown_of_own_;  // own index -> unknown slot (-1: anchor)
  std::vector<int> own_of_unknown_;
  std::vector<Edge> edges_;
  SparseCholesky rotation_factor_, translation_factor_;
  SparseMatrix H_, L_;        // the two local blocks (Krylov mode multiplies by them)
  Matrix kr_, kz_, kp_, kq_, kp_nbr_;  // Krylov: residual, preconditioned residual, direction, A p, neighbours' p
  Matrix W_, T_;              // d x d u (rotations), d x u (translations)
  Matrix B_, C_, W_new_, T_new_;
  Matrix nbr_R_;              // d x d m: neighbour rotations
  Matrix nbr_t_;              // d x m
  std::vector<char> nbr_have_;
  std::vector<int> neighbour_of_robot_;  // robot -> position in view.neighbours, -1
  std::vector<std::uint64_t> nbr_sequence_;
  std::vector<int> nbr_phase_;
  bool fresh_input_ = true;
  int stage_ = 1;
  int stable_ = 0;
  int stage_steps_ = 0;
  int iterations_ = 0;
};

}  // namespace asapp

#endif  // ASAPP_AGENT_DISTRIBUTED_CHORDAL_H_
