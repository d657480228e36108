#include "asapp/solver/local_gradient_step.h"

#include <algorithm>
#include <cmath>

#include "asapp/common/check.h"
#include "asapp/geometry/lifted.h"
#include "asapp/problem/sparse_product.h"
#include "lifted_kernels.h"

namespace asapp {

bool LocalStepOptions::IsValid(std::string* error) const {
  if (!(step > 0.0) || !std::isfinite(step)) {
    if (error) *error = "step size must be positive and finite, got " + std::to_string(step);
    return false;
  }
  if (!(precond_delta_relative > 0.0)) {
    if (error) *error = "precond_delta_relative must be positive";
    return false;
  }
  return true;
}

std::ostream& operator<<(std::ostream& os, const LocalStepOptions& o) {
  return os << "step " << o.step << (o.safeguard ? " (safeguarded)" : "") << ", preconditioned " << (o.precondition ? "yes" : "no")
            << ", delta " << o.precond_delta_relative << " x max diag(Q_aa)";
}

bool LocalGradientStepper::Initialize(const LocalProblem& problem, const LocalStepOptions& options,
                                      std::string* message) {
  problem_ = &problem;
  options_ = options;
  product_valid_ = false;
  full_step_held_ = false;
  Q_sa_ = problem.Q_as().transpose();
  Q_sa_.makeCompressed();
  // A robot with no neighbours (a team of one) has no separators to anchor its problem: its cost
  // is invariant under the global gauge, and the preconditioner (Q_aa + delta I)^-1 scales the
  // gauge's near-null directions by up to 1/delta, so the direction is mostly gauge and the
  // safeguard shrinks the step to nothing. It then keeps its first pose fixed instead (see header).
  anchor_columns_ = options.precondition && problem.num_neighbour_poses() == 0 && problem.num_own_poses() > 1
                        ? problem.dim() + 1
                        : 0;
  if (!options.precondition) return true;
  const SparseMatrix& Q = problem.Q_aa();
  const double delta = options.precond_delta_relative * Q.diagonal().maxCoeff();
  SparseMatrix A = Q;
  for (Index k = 0; k < A.rows(); ++k) A.coeffRef(k, k) += delta;
  if (anchor_columns_ > 0) {
    // Decouple the anchored pose: its rows and columns keep only their diagonal.
    const Index anchor = anchor_columns_;
    A.prune([anchor](Index row, Index col, double) { return row == col || (row >= anchor && col >= anchor); });
  }
  return factor_.Factorize(A, message);
}

void LocalGradientStepper::EuclideanGradient(const Matrix& X_a, const Matrix& Xhat_s) {
  ASAPP_DCHECK(problem_ != nullptr) << "Step before Initialize";
  if (!product_valid_) MultiplyRight(X_a, problem_->Q_aa(), &AX_);
  ASAPP_DCHECK((AX_ - X_a * problem_->Q_aa()).norm() <= 1e-9 * (1.0 + AX_.norm()))
      << "stale X Q_aa: InvalidateCache() missing after an outside change of X_a";
  product_valid_ = false;
  if (Xhat_s.cols() > 0) {
    MultiplyRight(Xhat_s, Q_sa_, &BX_);
  } else {
    BX_.setZero(X_a.rows(), X_a.cols());
  }
  rgrad_.noalias() = 2.0 * (AX_ + BX_);  // sizes rgrad_ too
}

double LocalGradientStepper::LocalCostChange(const Matrix& X, const Matrix& X_Q, const Matrix& X_new,
                                             const Matrix& X_new_Q) const {
  // g_a(X) - const = <X, X Q_aa> + 2 <X, Xhat Q_sa>, so with Q_aa symmetric
  //   g_a(X') - g_a(X) = <X' - X, X' Q_aa + X Q_aa + 2 Xhat Q_sa>.
  // Subtracting two evaluations of g_a instead loses the change in rounding noise once it falls
  // below ~1e-16 |<X, X Q_aa>| (on data/sim3_small every step was then rejected and the iterate
  // stalled at gradnorm ~4e-4); this form stays accurate to the size of the change itself.
  return (X_new - X).cwiseProduct(X_new_Q + X_Q + 2.0 * BX_).sum();
}

void LocalGradientStepper::InvalidateCache() {
  product_valid_ = false;
  have_previous_ = false;  // X_a moved by something else: its last change is no direction
  momentum_k_ = 0;
}

double LocalGradientStepper::GradientNorm(const Matrix& X_a, const Matrix& Xhat_s) {
  product_valid_ = false;
  return ProjectedGradientNorm(X_a, Xhat_s);
}

double LocalGradientStepper::ProjectedGradientNorm(const Matrix& X_a, const Matrix& Xhat_s) {
  EuclideanGradient(X_a, Xhat_s);
  LiftedTangentProjectionInPlace(X_a, &rgrad_, problem_->dim());
  return rgrad_.norm();
}

LocalStepResult LocalGradientStepper::Step(const Matrix& Xhat_s, Matrix* X_a) {
  if (options_.momentum && options_.safeguard) return MomentumStep(Xhat_s, X_a);
  return StepFrom(Xhat_s, X_a);
}

LocalStepResult LocalGradientStepper::MomentumStep(const Matrix& Xhat_s, Matrix* X_a) {
  const int d = problem_->dim();
  const double beta = have_previous_ ? static_cast<double>(momentum_k_) / (momentum_k_ + 3.0) : 0.0;
  start_ = *X_a;
  if (beta > 0.0) {
    // The start's product, for the restart test (the step below overwrites AX_).
    if (product_valid_) {
      start_Q_ = AX_;
    } else {
      MultiplyRight(start_, problem_->Q_aa(), &start_Q_);
    }
    LiftedTangentProjectionInPlace(*X_a, &velocity_, d);
    LiftedRetractionInPlace(X_a, velocity_, beta, d);
    product_valid_ = false;
  }
  LocalStepResult result = StepFrom(Xhat_s, X_a);
  // Restart when the result is worse than where this update started (same separators: BX_).
  if (beta > 0.0) {
    if (!product_valid_) MultiplyRight(*X_a, problem_->Q_aa(), &AX_);
    product_valid_ = true;
    if (LocalCostChange(start_, start_Q_, *X_a, AX_) > 0.0) {
      *X_a = start_;
      AX_.swap(start_Q_);
      momentum_k_ = 0;
      result = StepFrom(Xhat_s, X_a);
    }
  }
  velocity_ = *X_a - start_;
  have_previous_ = true;
  ++momentum_k_;
  return result;
}

LocalStepResult LocalGradientStepper::StepFrom(const Matrix& Xhat_s, Matrix* X_a) {
  const int d = problem_->dim();
  LocalStepResult result;
  result.gradnorm = ProjectedGradientNorm(*X_a, Xhat_s);
  if (options_.precondition) {
    // Anchored: the fixed pose's gradient columns are dropped, so its direction columns are 0.
    if (anchor_columns_ > 0) rgrad_.leftCols(anchor_columns_).setZero();
    factor_.SolveRight(rgrad_, &direction_);
    LiftedTangentProjectionInPlace(*X_a, &direction_, d);
  } else {
    direction_ = rgrad_;
  }
  result.direction_norm = direction_.norm();
  if (!options_.safeguard) {
    LiftedRetractionInPlace(X_a, direction_, -options_.step, d);
    result.step = options_.step;
    return result;
  }
  // Armijo backtracking on the local cost with the same separators: accept the first step
  // gamma_0 / 2^k with g(X') <= g(X) - c gamma <grad, eta>. Plain gradient steps start at
  // gamma_0 = step (the paper's constant step); preconditioned ones at min(step, gamma*), gamma*
  // the minimiser of g_a(X - gamma eta) = g_a(X) - gamma <G, eta> + gamma^2 <eta, eta Q_aa> (the
  // straight line, before the retraction; <G, eta> = <grad, eta> as eta is tangent).
  const double slope = rgrad_.cwiseProduct(direction_).sum();
  double gamma = options_.step;
  if (options_.precondition && !full_step_held_) {
    const double curvature = QuadraticForm(direction_, problem_->Q_aa());
    const double best = slope / (2.0 * curvature);
    if (curvature > 0.0 && best > 0.0) gamma = std::min(gamma, best);  // else (a critical point) the step
  }
  for (int k = 0; k <= options_.max_backtracks; ++k, gamma *= 0.5) {
    trial_ = *X_a;
    LiftedRetractionInPlace(&trial_, direction_, -gamma, d);
    MultiplyRight(trial_, problem_->Q_aa(), &trial_Q_);
    if (LocalCostChange(*X_a, AX_, trial_, trial_Q_) <= -options_.armijo * gamma * slope) {
      X_a->swap(trial_);
      AX_.swap(trial_Q_);  // X_a Q_aa of the new iterate: reused by the next Step
      product_valid_ = true;
      result.step = gamma;
      result.backtracks = k;
      full_step_held_ = k == 0 && gamma == options_.step;
      return result;
    }
  }
  full_step_held_ = false;
  result.step = 0.0;  // no acceptable step: keep X_a (AX_ still holds its product)
  product_valid_ = true;
  result.backtracks = options_.max_backtracks + 1;
  return result;
}

}  // namespace asapp
