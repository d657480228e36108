#include "asapp/solver/lifted_objective.h"

#include <cmath>

#include "asapp/common/check.h"
#include "asapp/problem/connection_laplacian.h"
#include "certificate_assembler.h"
#include "cholmod_factor.h"
#include "asapp/problem/sparse_product.h"
#include "lifted_kernels.h"
#include "tangent_hessian.h"

namespace asapp {

struct LiftedObjective::Impl {
  Impl(int d, const SparseMatrix& Q, const Measurements& ms)
      : assembler(d, Q), edges(internal::MakeEdgeTerms(ms)), tangent(d, Q.rows() / (d + 1), edges) {}
  internal::CertificateAssembler assembler;
  std::vector<internal::EdgeTerm> edges;
  internal::CholmodFactor data_factor;  // Q + delta I
  internal::TangentHessian tangent;     // 2 B^T (S + delta I) B at the current point
  SparseMatrix work;
  bool data_ready = false;
};

std::string PreconditionerName(LiftedPreconditioner preconditioner) {
  switch (preconditioner) {
    case LiftedPreconditioner::kNone: return "none";
    case LiftedPreconditioner::kDataMatrix: return "data-matrix";
    case LiftedPreconditioner::kTangentHessian: return "tangent-hessian";
    case LiftedPreconditioner::kAdaptive: return "adaptive";
  }
  return "unknown";
}

bool LiftedObjectiveOptions::IsValid(std::string* error) const {
  if (!(preconditioner_shift > 0.0) || !std::isfinite(preconditioner_shift)) {
    if (error) *error = "preconditioner_shift must be finite and > 0";
    return false;
  }
  if (!(tangent_shift > 0.0) || !std::isfinite(tangent_shift)) {
    if (error) *error = "tangent_shift must be finite and > 0";
    return false;
  }
  if (!(adaptive_switch_ratio > 0.0)) {
    if (error) *error = "adaptive_switch_ratio must be > 0";
    return false;
  }
  return true;
}

LiftedObjective::LiftedObjective(int d, std::size_t n, const Measurements& ms, const LiftedObjectiveOptions& options)
    : d_(d), Q_(BuildConnectionLaplacian(d, n, ms)), options_(options) {
  std::string error;
  ASAPP_CHECK(options.IsValid(&error)) << "invalid LiftedObjectiveOptions: " << error;
  impl_ = std::make_unique<Impl>(d, Q_, ms);
}

LiftedObjective::~LiftedObjective() = default;

bool LiftedObjective::Setup(std::string* message) {
  impl_->data_ready = false;
  tangent_mode_ = options_.preconditioner == LiftedPreconditioner::kTangentHessian;
  use_tangent_now_ = false;
  delta_ = 0.0;
  if (options_.preconditioner == LiftedPreconditioner::kNone) return true;
  const double scale = Q_.rows() > 0 ? Q_.diagonal().cwiseAbs().maxCoeff() : 0.0;
  delta_ = options_.preconditioner_shift * (scale > 0.0 ? scale : 1.0);
  tangent_delta_ = options_.tangent_shift * (scale > 0.0 ? scale : 1.0);
  impl_->assembler.Assemble(nullptr, delta_, 0.0, &impl_->work);
  if (!impl_->data_factor.Analyze(impl_->work, d_ + 1, message) || !impl_->data_factor.Factorize(impl_->work, message)) {
    delta_ = 0.0;
    tangent_mode_ = false;
    return false;
  }
  ++factorizations_;
  impl_->data_ready = true;
  return true;
}

std::size_t LiftedObjective::FactorNonZeros() const {
  return impl_->data_ready ? impl_->data_factor.FactorNonZeros() : 0;
}

double LiftedObjective::Cost(const Matrix& X) { return internal::EdgeCost(X, impl_->edges, d_, nullptr); }

double LiftedObjective::Linearize(const Matrix& X, Matrix* gradient) {
  X_ = X;
  const double f = internal::EdgeCost(X_, impl_->edges, d_, &XQ_);
  internal::ComputeLambdaBlocks(X_, XQ_, d_, &lambda_);
  // grad = 2 (X Q - X Lambda): Y blocks 2 ((XQ)_Y - Y Lambda_k), p columns 2 (XQ)_p.
  *gradient = XQ_;
  internal::SubtractLambda(X_, lambda_, d_, gradient);
  *gradient *= 2.0;
  RefreshPreconditioner();
  return f;
}

void LiftedObjective::RefreshPreconditioner() {
  const long calls = precondition_calls_;
  precondition_calls_ = 0;
  use_tangent_now_ = false;
  if (!impl_->data_ready) return;
  // The tangent factor grows with the rank (t coordinates per pose), so kAdaptive decides afresh
  // for every rank of the staircase.
  if (options_.preconditioner == LiftedPreconditioner::kAdaptive && X_.rows() != adaptive_rank_) {
    adaptive_rank_ = X_.rows();
    tangent_mode_ = false;
  }
  if (options_.preconditioner == LiftedPreconditioner::kAdaptive && !tangent_mode_ && calls > 0) {
    // tCG iteration with the data-matrix factor: two triangular solves (4 flops per factor entry
    // and row of X) and one product V Q (2 flops per entry and row). Switch when the iterations
    // spent at the previous point cost more than adaptive_switch_ratio tangent factorizations.
    const double r = static_cast<double>(X_.rows());
    const double iteration = 4.0 * r * static_cast<double>(impl_->data_factor.FactorNonZeros()) +
                             2.0 * r * static_cast<double>(Q_.nonZeros());
    if (impl_->tangent.Analyze(X_.rows()) &&
        static_cast<double>(calls) * iteration > options_.adaptive_switch_ratio * impl_->tangent.FactorFlops())
      tangent_mode_ = true;
  }
  if (tangent_mode_) {
    ++factorizations_;
    // Slightly indefinite away from a minimum: one retry with the larger data-matrix shift.
    use_tangent_now_ = impl_->tangent.Factorize(X_, &lambda_, tangent_delta_);
    if (!use_tangent_now_ && delta_ > tangent_delta_) {
      ++factorizations_;
      use_tangent_now_ = impl_->tangent.Factorize(X_, &lambda_, delta_);
    }
  }
}

void LiftedObjective::HessianVectorProduct(const Matrix& V, Matrix* HV) {
  MultiplyRight(V, Q_, HV);
  internal::SubtractLambda(V, lambda_, d_, HV);
  *HV *= 2.0;
  internal::ProjectTangentInPlace(X_, d_, HV);
}

void LiftedObjective::Precondition(const Matrix& V, Matrix* PV) {
  ++precondition_calls_;
  if (use_tangent_now_) {
    impl_->tangent.Apply(V, PV);
    return;
  }
  if (!impl_->data_ready) {
    *PV = V;
    return;
  }
  impl_->data_factor.SolveRight(V, PV);
  *PV *= 0.5;
  internal::ProjectTangentInPlace(X_, d_, PV);
}

void LiftedObjective::Retract(const Matrix& V, Matrix* X_new) { internal::RetractPolar(X_, V, d_, X_new); }

}  // namespace asapp
