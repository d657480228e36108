#include "asapp/solver/certificate.h"

#include <Spectra/SymEigsSolver.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ostream>

#include "asapp/common/check.h"
#include "certificate_assembler.h"
#include "cholmod_factor.h"
#include "asapp/problem/sparse_product.h"
#include "lifted_kernels.h"

namespace asapp {
namespace {

// The operation x -> (S + sigma I)^{-1} x for Spectra, through the CHOLMOD factor.
class InverseOperator {
 public:
  using Scalar = double;
  explicit InverseOperator(const internal::CholmodFactor& factor)
      : factor_(factor), in_(factor.rows(), 1), out_(factor.rows(), 1) {}
  Index rows() const { return factor_.rows(); }
  Index cols() const { return factor_.rows(); }
  void perform_op(const double* x_in, double* y_out) const {
    std::copy(x_in, x_in + rows(), in_.data());
    factor_.Solve(in_, &out_);
    std::copy(out_.data(), out_.data() + rows(), y_out);
  }

 private:
  const internal::CholmodFactor& factor_;
  mutable Matrix in_, out_;
};

void CheckQ(int d, const SparseMatrix& Q) {
  ASAPP_CHECK(d == 2 || d == 3) << "dimension must be 2 or 3, got " << d;
  ASAPP_CHECK(Q.rows() == Q.cols() && Q.rows() % (d + 1) == 0) << "Q must be (d+1)n square";
  ASAPP_CHECK(Q.isCompressed()) << "Q must be compressed";
}

}  // namespace

bool SaddleForScale(double lambda_min, double squared_norm, double cost, double relative, double noise) {
  return relative > 0.0 && lambda_min < -noise && -lambda_min * squared_norm > relative * std::abs(cost);
}

double CertificateScale(const SparseMatrix& Q) {
  const double scale = Q.rows() > 0 ? Q.diagonal().cwiseAbs().maxCoeff() : 0.0;
  return scale > 0.0 ? scale : 1.0;
}

Matrix ComputeLambdaBlocks(const SparseMatrix& Q, const Matrix& X, int d) {
  CheckQ(d, Q);
  Matrix XQ, lambda;
  MultiplyRight(X, Q, &XQ);
  internal::ComputeLambdaBlocks(X, XQ, d, &lambda);
  return lambda;
}

SparseMatrix BuildCertificateMatrix(const SparseMatrix& Q, const Matrix& lambda, int d) {
  CheckQ(d, Q);
  const Index n = Q.rows() / (d + 1);
  ASAPP_CHECK(lambda.rows() == d && lambda.cols() == d * n) << "lambda must be d x dn";
  std::vector<Triplet> triplets;
  triplets.reserve(static_cast<std::size_t>(Q.nonZeros() + n * d * d));
  for (Index j = 0; j < Q.outerSize(); ++j)
    for (SparseMatrix::InnerIterator it(Q, j); it; ++it) triplets.emplace_back(it.row(), it.col(), it.value());
  for (Index k = 0; k < n; ++k)
    for (int a = 0; a < d; ++a)
      for (int b = 0; b < d; ++b) triplets.emplace_back(k * (d + 1) + a, k * (d + 1) + b, -lambda(a, k * d + b));
  SparseMatrix S(Q.rows(), Q.cols());
  S.setFromTriplets(triplets.begin(), triplets.end());
  S.makeCompressed();
  return S;
}

bool CertificateOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!(eta_relative > 0.0) || !std::isfinite(eta_relative)) return fail("eta_relative must be finite and > 0");
  if (lanczos_vectors < 3) return fail("lanczos_vectors must be >= 3");
  if (max_restarts < 1) return fail("max_restarts must be >= 1");
  if (!(eigen_tolerance > 0.0 && eigen_tolerance < 1.0)) return fail("eigen_tolerance must be in (0, 1)");
  if (!(shift_growth > 1.0) || !std::isfinite(shift_growth)) return fail("shift_growth must be finite and > 1");
  if (!(lanczos_shift_relative > 0.0 && lanczos_shift_relative <= 1.0))
    return fail("lanczos_shift_relative must be in (0, 1]");
  if (max_shift_attempts < 1) return fail("max_shift_attempts must be >= 1");
  return true;
}

std::ostream& operator<<(std::ostream& os, const CertificateOptions& o) {
  os << "eta_relative = " << o.eta_relative << "\n"
     << "lanczos_vectors = " << o.lanczos_vectors << "\n"
     << "max_restarts = " << o.max_restarts << "\n"
     << "eigen_tolerance = " << o.eigen_tolerance << "\n"
     << "shift_growth = " << o.shift_growth << "\n"
     << "lanczos_shift_relative = " << o.lanczos_shift_relative << "\n"
     << "max_shift_attempts = " << o.max_shift_attempts << "\n";
  return os;
}

struct CertificateVerifier::Impl {
  Impl(int d, const SparseMatrix& Q) : assembler(d, Q) {}
  internal::CertificateAssembler assembler;
  internal::CholmodFactor factor;
  bool analyzed = false;
};

CertificateVerifier::CertificateVerifier(int d, const SparseMatrix& Q, const CertificateOptions& options)
    : d_(d), Q_(Q), options_(options) {
  std::string error;
  ASAPP_CHECK(options.IsValid(&error)) << "invalid CertificateOptions: " << error;
  CheckQ(d, Q);
  eta_ = options.eta_relative * CertificateScale(Q);
  impl_ = std::make_unique<Impl>(d, Q);
}

CertificateVerifier::~CertificateVerifier() = default;

SparseMatrix CertificateVerifier::Assemble(const Matrix& lambda, double shift) const {
  SparseMatrix A;
  impl_->assembler.Assemble(&lambda, shift, 0.0, &A);
  return A;
}

CertificateResult CertificateVerifier::Verify(const Matrix& X) { return VerifyLambda(ComputeLambdaBlocks(Q_, X, d_)); }

CertificateResult CertificateVerifier::VerifyLambda(const Matrix& lambda) {
  const auto start = std::chrono::steady_clock::now();
  CertificateResult result;
  result.eta = eta_;
  auto finish = [&result, start]() {
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
  };
  if (!impl_->analyzed) {
    if (!impl_->factor.Analyze(impl_->assembler.pattern(), d_ + 1, &result.message)) return finish();
    impl_->analyzed = true;
  }
  // The smallest tried shift that makes S + sigma I positive definite: first sigma_L = eta *
  // lanczos_shift_relative (at a certified optimum this succeeds and separates the null space of
  // S, mapped to 1/sigma_L, from the rest of the spectrum), then eta, then eta * growth^k.
  double sigma = eta_ * options_.lanczos_shift_relative;
  SparseMatrix A;
  bool factorized = false;
  std::string why;
  for (int attempt = 0; attempt < options_.max_shift_attempts; ++attempt) {
    impl_->assembler.Assemble(&lambda, sigma, 0.0, &A);
    ++result.factorizations;
    if (impl_->factor.Factorize(A, &why)) {
      factorized = true;
      break;
    }
    sigma = sigma < eta_ ? eta_ : sigma * options_.shift_growth;
  }
  if (!factorized) {
    result.message = "S + sigma I is not positive definite up to sigma = " + std::to_string(sigma) + " (" + why + ")";
    return finish();
  }
  result.shift = sigma;
  InverseOperator op(impl_->factor);
  const Index size = A.rows();
  const Index ncv = std::min<Index>(options_.lanczos_vectors, size);
  if (ncv < 2) {
    result.message = "matrix too small for the Lanczos solver";
    return finish();
  }
  Spectra::SymEigsSolver<InverseOperator> eigs(op, 1, ncv);
  eigs.init();
  eigs.compute(Spectra::SortRule::LargestAlge, options_.max_restarts, options_.eigen_tolerance);
  result.operations = static_cast<int>(eigs.num_operations());
  if (eigs.info() != Spectra::CompInfo::Successful) {
    result.message = "Lanczos did not converge after " + std::to_string(eigs.num_iterations()) + " restarts";
    if (sigma <= eta_) {
      // The factorization alone proves lambda_min > -sigma >= -eta: certified, with that bound
      // reported in place of the eigenvalue (no eigenvector).
      result.converged = true;
      result.certified = true;
      result.lambda_min = -sigma;
      result.message += "; lambda_min >= -" + std::to_string(sigma) + " by Cholesky of S + sigma I";
    }
    return finish();
  }
  const double mu = eigs.eigenvalues()(0);
  result.converged = mu > 0.0;
  if (!result.converged) {
    result.message = "non-positive Ritz value of (S + sigma I)^{-1}";
    return finish();
  }
  result.lambda_min = 1.0 / mu - sigma;
  result.eigenvector = eigs.eigenvectors().col(0).normalized();
  result.certified = result.lambda_min >= -eta_;
  return finish();
}

}  // namespace asapp
