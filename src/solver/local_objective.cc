#include "asapp/solver/local_objective.h"

#include <cmath>

#include "asapp/common/check.h"
#include "asapp/problem/sparse_product.h"
#include "lifted_kernels.h"

namespace asapp {

bool LocalObjectiveOptions::IsValid(std::string* error) const {
  if (!(precond_delta_relative > 0.0) || !std::isfinite(precond_delta_relative)) {
    if (error) *error = "precond_delta_relative must be positive and finite";
    return false;
  }
  return true;
}

LocalObjective::LocalObjective(const LocalProblem& problem, const Matrix& Xhat_s)
    : problem_(&problem), Xhat_s_(&Xhat_s), Q_sa_(problem.Q_as().transpose()) {
  Q_sa_.makeCompressed();
}

bool LocalObjective::Setup(const LocalObjectiveOptions& options, std::string* message) {
  have_factor_ = false;
  delta_ = 0.0;
  if (!options.IsValid(message)) return false;
  if (!options.precondition) return true;
  const SparseMatrix& Q = problem_->Q_aa();
  if (Q.rows() == 0) return true;
  const double scale = Q.diagonal().cwiseAbs().maxCoeff();
  const double delta = options.precond_delta_relative * (scale > 0.0 ? scale : 1.0);
  SparseMatrix A = Q;
  for (Index k = 0; k < A.rows(); ++k) A.coeffRef(k, k) += delta;
  if (!factor_.Factorize(A, message)) return false;
  have_factor_ = true;
  delta_ = delta;
  return true;
}

double LocalObjective::Cost(const Matrix& X) { return problem_->Cost(X, *Xhat_s_); }

double LocalObjective::Linearize(const Matrix& X, Matrix* gradient) {
  X_ = X;
  // M = X Q_aa + Xhat_s Q_sa; grad = 2 (M - X Lambda(M)) on the Y blocks, 2 M on the p columns.
  MultiplyRight(X_, problem_->Q_aa(), &M_);
  if (Xhat_s_->cols() > 0) M_.noalias() += *Xhat_s_ * Q_sa_;
  internal::ComputeLambdaBlocks(X_, M_, problem_->dim(), &lambda_);
  *gradient = M_;
  internal::SubtractLambda(X_, lambda_, problem_->dim(), gradient);
  *gradient *= 2.0;
  return problem_->Cost(X_, *Xhat_s_);
}

void LocalObjective::HessianVectorProduct(const Matrix& V, Matrix* HV) {
  MultiplyRight(V, problem_->Q_aa(), HV);
  internal::SubtractLambda(V, lambda_, problem_->dim(), HV);
  *HV *= 2.0;
  internal::ProjectTangentInPlace(X_, problem_->dim(), HV);
}

void LocalObjective::Precondition(const Matrix& V, Matrix* PV) {
  if (!have_factor_) {
    *PV = V;
    return;
  }
  factor_.SolveRight(V, PV);
  *PV *= 0.5;
  internal::ProjectTangentInPlace(X_, problem_->dim(), PV);
}

void LocalObjective::Retract(const Matrix& V, Matrix* X_new) {
  internal::RetractPolar(X_, V, problem_->dim(), X_new);
}

bool LocalRtrOptions::IsValid(std::string* error) const {
  if (iterations < 1) {
    if (error) *error = "RTR iterations per update must be >= 1, got " + std::to_string(iterations);
    return false;
  }
  if (max_inner_iterations < 1) {
    if (error) *error = "RTR inner iterations must be >= 1";
    return false;
  }
  return objective.IsValid(error);
}

std::ostream& operator<<(std::ostream& os, const LocalRtrOptions& o) {
  return os << "local RTR, " << o.iterations << " outer iterations per update (tCG <= " << o.max_inner_iterations
            << "), preconditioned " << (o.objective.precondition ? "yes" : "no") << ", delta "
            << o.objective.precond_delta_relative << " x max diag(Q_aa)";
}

bool LocalRtrStepper::Initialize(const LocalProblem& problem, const LocalRtrOptions& options, std::string* message) {
  if (!options.IsValid(message)) return false;
  problem_ = &problem;
  options_ = options;
  rtr_ = RtrOptions{};
  rtr_.max_iterations = options.iterations;
  rtr_.max_inner_iterations = options.max_inner_iterations;
  objective_ = std::make_unique<LocalObjective>(problem, no_separators_);
  return objective_->Setup(options.objective, message);
}

LocalStepResult LocalRtrStepper::Step(const Matrix& Xhat_s, Matrix* X_a) {
  ASAPP_CHECK(objective_ != nullptr) << "LocalRtrStepper::Step before Initialize";
  objective_->SetSeparators(Xhat_s);
  start_ = *X_a;
  summary_ = MinimizeTrustRegion(*objective_, rtr_, X_a);
  objective_->SetSeparators(no_separators_);  // do not keep a reference to the caller's matrix
  LocalStepResult result;
  result.gradnorm = summary_.initial_gradient_norm;
  result.direction_norm = (*X_a - start_).norm();
  result.step = summary_.accepted_steps > 0 ? 1.0 : 0.0;
  result.backtracks = summary_.iterations - summary_.accepted_steps;
  return result;
}

}  // namespace asapp
