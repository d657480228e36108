/// \file
/// The global-optimality certificate of (P2): S(X) = Q - Lambda(X) and its minimum eigenvalue.
///
/// Lambda(X) is block diagonal, one d x d block per pose in the rotation rows and columns of that
/// pose's (d+1) x (d+1) diagonal block (zero in the translation row and column):
///   Lambda_k = sym(Y_k^T (X Q)_{Y_k}),
/// the Lagrange multipliers of the constraints Y_k^T Y_k = I at a first-order critical point
/// (there X Q = X Lambda, i.e. X S = 0). By the optimality conditions of SE-Sync (Rosen et al.,
/// IJRR 2019) and Boumal's "Riemannian staircase" argument: if X is a first-order critical point of the rank-r
/// problem and S(X) is positive semidefinite, then Z = X^T X is optimal for the SDP relaxation
/// and f(X) is a lower bound on the MLE optimum f* of (P1) (equal to it when X has rank d).
/// If S(X) has an eigenvalue lambda < 0 with unit eigenvector v, then [X; 0] is a saddle of the
/// rank r+1 problem and the direction [0; v^T] has curvature <V, Hess V> = 2 lambda < 0.
///
/// Numerically S(X*) is singular (X S = 0 and the global translation direction lie in its null
/// space), so its computed minimum eigenvalue is ~0 at an optimum, slightly negative through the
/// finite accuracy of X. The test is therefore lambda_min(S) >= -eta with
///   eta = eta_relative * max_i Q_ii,
/// a tolerance relative to the scale of Q (max_i Q_ii is within a factor of the maximum degree of
/// ||Q||_2; eta_relative = 1e-6 by default). lambda_min is computed by shift-invert Lanczos: with
/// a shift sigma > 0 such that S + sigma I is positive definite (a sparse Cholesky factorization
/// succeeds, which already proves lambda_min > -sigma), the largest eigenvalue mu of
/// (S + sigma I)^{-1} (Spectra's SymEigsSolver, one CHOLMOD solve per operation) gives
/// lambda_min = 1/mu - sigma. The shifts tried are sigma_L = 1e-3 eta, then eta, then eta 10^k.
/// At a certified optimum sigma_L succeeds; its tiny value maps the null space of S to 1/sigma_L,
/// far above the images 1/(lambda + sigma_L) of the small positive eigenvalues, which with
/// sigma = eta would crowd next to 1/eta and slow Lanczos down on long chains (docs/DESIGN.md
/// "Numerics of the certifying solver"). When S + eta I is not definite, the first shift
/// that works gives lambda_min < -eta and its eigenvector, the escape direction of the staircase.
/// Should Lanczos not converge after a successful factorization with sigma <= eta, the test still
/// certifies (the factorization proves lambda_min > -sigma) and reports lambda_min = -sigma.
#ifndef ASAPP_SOLVER_CERTIFICATE_H_
#define ASAPP_SOLVER_CERTIFICATE_H_

#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "asapp/common/types.h"

namespace asapp {

/// max_i Q_ii: the scale of Q that eta is relative to (1 for an all-zero Q).
double CertificateScale(const SparseMatrix& Q);

/// Lambda(X) blocks (d x dn, block k = sym(Y_k^T (X Q)_{Y_k})) for X of size r x (d+1)n.
Matrix ComputeLambdaBlocks(const SparseMatrix& Q, const Matrix& X, int d);

/// S = Q - Lambda as a sparse (d+1)n square matrix (full symmetric storage). `lambda` is d x dn.
SparseMatrix BuildCertificateMatrix(const SparseMatrix& Q, const Matrix& lambda, int d);

/// The scale test of a negative lambda_min that passed -eta (certifying_solver.h "Scale of eta"):
/// true when lambda_min < -noise and -lambda_min * squared_norm > relative * |cost|, with
/// squared_norm = ||X||_F^2 and cost = f(X); the point is then a saddle after all. `noise` is the
/// level below which a negative lambda_min is round-off (the first shift sigma_L = 1e-3 eta: its
/// factorization succeeds at every optimum); without it a zero-cost optimum (noise-free data)
/// would fail on round-off. False for relative <= 0.
bool SaddleForScale(double lambda_min, double squared_norm, double cost, double relative, double noise);

/// Options of the certificate test.
struct CertificateOptions {
  double eta_relative = 1e-6;      ///< eta = eta_relative * max_i Q_ii (see file comment).
  int lanczos_vectors = 16;        ///< Krylov basis size of the Lanczos solver (Spectra's ncv).
  int max_restarts = 500;          ///< Implicit restarts of the Lanczos solver at most.
  double eigen_tolerance = 1e-8;   ///< Relative accuracy of the Ritz value mu.
  double lanczos_shift_relative = 1e-3;  ///< First shift sigma_L = this * eta (see file comment).
  double shift_growth = 10.0;      ///< sigma <- shift_growth * sigma when S + sigma I is not definite.
  int max_shift_attempts = 40;     ///< Factorizations of S + sigma I tried at most.

  /// True when the fields are in range; otherwise false and, if `error` is set, the reason.
  bool IsValid(std::string* error) const;
};

/// Prints the options as `name = value` lines.
std::ostream& operator<<(std::ostream& os, const CertificateOptions& options);

/// Outcome of one certificate test.
struct CertificateResult {
  bool converged = false;   ///< The eigensolver produced lambda_min (false: see message).
  bool certified = false;   ///< converged and lambda_min >= -eta.
  double lambda_min = 0.0;  ///< Minimum eigenvalue of S (when converged; -sigma if only the factorization bounds it).
  double eta = 0.0;         ///< The tolerance used.
  double shift = 0.0;       ///< sigma of the factorization the Lanczos solver used.
  Vector eigenvector;       ///< Unit eigenvector of lambda_min, length (d+1)n (when converged).
  int factorizations = 0;   ///< Cholesky factorizations of S + sigma I tried.
  int operations = 0;       ///< Solves done by the Lanczos solver.
  double seconds = 0.0;     ///< Wall-clock time.
  std::string message;      ///< Why it did not converge (empty otherwise).
};

/// Tests S(X) >= -eta I for one pose graph's Q (see file comment). Analyzes the sparsity of S once;
/// each Verify refactorizes. Q must outlive the object. Not thread-safe.
class CertificateVerifier {
 public:
  /// Q is (d+1)n square, symmetric, compressed. Options must be valid (checked).
  CertificateVerifier(int d, const SparseMatrix& Q, const CertificateOptions& options = {});
  ~CertificateVerifier();
  CertificateVerifier(const CertificateVerifier&) = delete;
  CertificateVerifier& operator=(const CertificateVerifier&) = delete;

  /// eta of the test.
  double eta() const { return eta_; }

  /// The test at X (r x (d+1)n); computes Lambda(X).
  CertificateResult Verify(const Matrix& X);
  /// The test for given Lambda blocks (d x dn).
  CertificateResult VerifyLambda(const Matrix& lambda);

  /// S + shift I in the verifier's sparsity pattern (Q's plus full diagonal blocks).
  SparseMatrix Assemble(const Matrix& lambda, double shift) const;

 private:
  struct Impl;
  int d_ = 0;
  const SparseMatrix& Q_;
  CertificateOptions options_;
  double eta_ = 0.0;
  std::unique_ptr<Impl> impl_;
};

}  // namespace asapp

#endif  // ASAPP_SOLVER_CERTIFICATE_H_
