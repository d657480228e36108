/// \file
/// The team's own certificate: lambda_min of S(X) = Q - Lambda(X) computed robot by robot, with
/// no robot holding Q, X or S (docs/DESIGN.md "Distributed verification").
///
/// Robot a holds its rows of S: its block of Q (Q_aa, Q_as, from its own and its shared edges)
/// and its Lambda blocks Lambda_k = sym(Y_k^T (X Q)_{Y_k}) for its own poses k, from its own
/// columns of X Q = X_a Q_aa + Xhat_s Q_sa (the separators of X fresh: one exchange). A product
/// v S needs, besides robot a's own entries of v, only its neighbours' entries on the separator
/// poses (one exchange of separator-sized vectors); the scalars of the eigensolver are sums of the
/// robots' shares (reductions). LOBPCG (solver/lobpcg.h) with a block-Jacobi preconditioner
/// (robot a's (S_aa + sigma I)^{-1}, its own CHOLMOD factor) and a coarse level (each robot's
/// restriction of the team's null vectors: the rows of X and the translation direction) finds
/// the lowest eigenvalue from a block of random rows (each robot draws its own entries). The
/// coarse level is what keeps the iteration count small on long chains (city10000, 5 robots:
/// 20 iterations instead of 1,600); docs/DESIGN.md "Distributed verification" has the figures.
///
/// The test is the centralized one's (solver/certificate.h): certified when lambda_min >= -eta,
/// eta = eta_relative * max_i Q_ii. The residual tolerance is relative to the same scale.
#ifndef ASAPP_SOLVER_TEAM_CERTIFICATE_H_
#define ASAPP_SOLVER_TEAM_CERTIFICATE_H_

#include <cstdint>
#include <iosfwd>
#include <string>

#include "asapp/common/types.h"
#include "asapp/solver/team_objective.h"

namespace asapp {

/// Options of the team's verification.
struct TeamVerifyOptions {
  double eta_relative = 1e-6;        ///< eta = eta_relative * max_i Q_ii (as `asapp certify`).
  double tolerance_relative = 1e-7;  ///< LOBPCG residual tolerance, relative to max_i Q_ii (0.1 eta).
  int random_vectors = 4;            ///< Rows of the (random) start block.
  int max_iterations = 3000;         ///< LOBPCG iterations at most.
  double precondition_shift_relative = 1e-6;  ///< First sigma of the S_aa + sigma I factors.
  bool coarse = true;                ///< Add the coarse level (TeamObjective::BuildCertificateCoarseSpace).
  int coarse_iterations = 500;       ///< Iterations with the coarse level before block Jacobi alone.
  double coarse_floor_relative = 1e-6;  ///< Floor of |S_0|'s eigenvalues, relative to max_i Q_ii.
  unsigned seed = 1;                 ///< Of the random rows (robot a draws from seed and a).
  /// Stop as soon as a Ritz value proves lambda_min < -eta (enough for a saddle escape).
  bool stop_at_saddle = false;
  /// The scale test of `asapp certify` (CertifyOptions::saddle_cost_relative): a negative Ritz
  /// value that passed -eta still makes X a saddle when |lambda| ||X||_F^2 > this |f(X)| (one
  /// more exchange and two sums, only then), for Ritz values below -tolerance_relative max_i Q_ii
  /// (what the eigensolver resolves at an iterate that is critical only to the run's gradient
  /// tolerance). The Ritz value bounds lambda_min from above, so the test can only find saddles,
  /// never certify more. 0 turns it off.
  double saddle_cost_relative = 1e-5;

  bool IsValid(std::string* error) const;
};

/// Outcome of one verification.
struct TeamVerification {
  bool converged = false;    ///< The eigensolver met its stopping rule.
  bool certified = false;    ///< converged, lambda_min >= -eta and the scale test passed.
  bool scale_saddle = false; ///< lambda_min passed -eta but the scale test found a saddle.
  double lambda_min = 0.0;   ///< Lowest Ritz value of S (an upper bound on its lowest eigenvalue).
  double residual = 0.0;     ///< Its residual norm (lambda_min is that close to an eigenvalue).
  double eta = 0.0;          ///< The tolerance used.
  double scale = 0.0;        ///< max_i Q_ii.
  Matrix eigenvector;        ///< The unit Ritz vector, 1 x total_cols (team order).
  int iterations = 0;
  int products = 0;          ///< Products v S: one separator exchange each.
  std::uint64_t reductions = 0;  ///< Team sums (Gram matrices, coarse coefficients).
  int fallback_robots = 0;   ///< Robots whose S_aa + sigma I did not factorize (Q_aa's factor).
  Index coarse_dimension = 0;  ///< Coarse vectors of the preconditioner (0: none).
  bool coarse_converged = false;  ///< The run with the coarse level converged (no fallback).
  std::uint64_t exchanges = 0;      ///< Separator exchanges (the Lambda one and the products).
  std::uint64_t messages = 0;       ///< Separator messages (one per neighbour per exchange).
  std::uint64_t bytes = 0;          ///< Their payload.
  double seconds = 0.0;
  std::string message;       ///< Why it did not converge.
};

/// Verifies the team iterate X (a team vector, r x total_cols) with the team's objective
/// (Setup done). Options must be valid (checked).
TeamVerification VerifyTeam(TeamObjective& objective, const Matrix& X, const TeamVerifyOptions& options = {});

/// Outcome of one escape from a saddle to the next rank.
struct TeamEscape {
  bool escaped = false;
  double step = 0.0;          ///< alpha of the accepted trial.
  double cost_before = 0.0;   ///< f(X).
  double cost_after = 0.0;    ///< f at the new point.
  int trials = 0;             ///< Costs evaluated (one exchange and one reduction each).
};

/// The staircase's escape, robot by robot: from the critical point X (r rows) whose certificate
/// found lambda < 0 with unit eigenvector v (1 x total_cols), the team tries [X; 0] + alpha [0; v]
/// (each robot retracts its own block), from alpha_0 = initial_step / max_k ||v_{Y_k}|| (a max over
/// robots), halving alpha until f < f(X) + lambda alpha^2 / 2 (half the decrease the curvature
/// 2 lambda predicts), at most max_halvings times. On success *X_new (r + 1 rows) is the point.
TeamEscape EscapeSaddle(TeamObjective& objective, const Matrix& X, const Matrix& v, double lambda, Matrix* X_new,
                        double initial_step = 1.0, int max_halvings = 40);

/// One line: certified or not, lambda_min, eta, iterations, exchanges, seconds.
std::string BriefReport(const TeamVerification& v);

}  // namespace asapp

#endif  // ASAPP_SOLVER_TEAM_CERTIFICATE_H_
