// Private to src/solver: the parts of a verification that the in-process team (team_certificate.cc)
// and a robot alone in its process (robot_certificate.cc) share, so both run the same iteration.
#ifndef ASAPP_SRC_SOLVER_CERTIFICATE_RUN_H_
#define ASAPP_SRC_SOLVER_CERTIFICATE_RUN_H_

#include <functional>

#include "asapp/common/types.h"
#include "asapp/solver/lobpcg.h"
#include "asapp/solver/team_certificate.h"

namespace asapp {
namespace internal {

/// Robot `robot`'s block of the random start rows (rows x cols): the same numbers in every executor.
Matrix RandomStartRows(int rows, Index cols, unsigned seed, int robot);

/// LOBPCG from `start` with the coarse level first (build_coarse returns its dimension) and the
/// block-Jacobi level alone after (drop_coarse) when that did not converge within
/// coarse_iterations; fills v's eigensolver fields (converged .. message, certified from v->eta).
void RunCertificateEigensolver(RowBlockOperator& op, const Matrix& start, const TeamVerifyOptions& options,
                               const std::function<Index()>& build_coarse, const std::function<void()>& drop_coarse,
                               TeamVerification* v);

/// The scale test after the eigensolver (TeamVerifyOptions::saddle_cost_relative): when v passed
/// -eta with a negative Ritz value, `squared_norm` (team ||X||_F^2) and `cost` (team f(X)) are
/// asked for and, should the test find a saddle, v is no longer certified (scale_saddle, message).
void ApplyScaleTest(const TeamVerifyOptions& options, const std::function<double()>& squared_norm,
                    const std::function<double()>& cost, TeamVerification* v);

/// The staircase's backtracking (EscapeSaddle, EscapeSaddleRobot): from alpha_0, halving up to
/// max_halvings times, `trial(alpha, &point)` forms the retracted point and returns the team cost
/// there; accepted when finite and below e->cost_before + lambda alpha^2 / 2 (*point moves into
/// *accepted). Fills e's step, cost_after, trials and escaped.
void BacktrackEscape(double alpha0, double lambda, int max_halvings,
                     const std::function<double(double alpha, Matrix* point)>& trial, Matrix* accepted, TeamEscape* e);

/// Largest ||v_{Y_k}|| over the pose blocks of v (1 x (d+1)k): the escape's step scale.
double MaxRotationBlockNorm(const Matrix& v, int d);

}  // namespace internal
}  // namespace asapp

#endif  // ASAPP_SRC_SOLVER_CERTIFICATE_RUN_H_
