// One robot's part of the team's cost over a link (see asapp/solver/robot_objective.h).
#include "asapp/solver/robot_objective.h"

#include <algorithm>
#include <cmath>

#include "asapp/common/check.h"
#include "asapp/problem/sparse_product.h"
#include "asapp/solver/sparse_cholesky.h"
#include "certificate_kernels.h"
#include "lifted_kernels.h"
#include "robot_share.h"

namespace asapp {
struct RobotObjective::Impl : internal::RobotShare {
  using RobotShare::RobotShare;
  SparseCholesky factor;
  double scale = 1.0;       // this robot's max diag Q_aa
  double team_scale = 0.0;  // the team's (the first coarse build asks for it)
  int coarse_levels = 0;
  Matrix X_a, lambda, M, out, V_hat, X_hat;
  internal::CoarseSpace coarse;  // its coarse vectors (own columns)
  Index coarse_offset = 0;
  Matrix coarse_inverse;  // (U Q U^T + floor I)^{-1}, every robot's copy; empty: none
  void BuildCoarse();
};

void RobotObjective::Impl::BuildCoarse() {
  coarse_inverse.resize(0, 0);
  const Index cap = link.max_coarse_dimension() > 0 ? link.max_coarse_dimension() : internal::kRefineCoarseMaxDimension;
  coarse.Build(X_a, d, internal::RefineCoarseLevels(coarse_levels, num_robots, X_a.rows(), cap));
  const Matrix UQU = CoarseGram(coarse, nullptr, &coarse_offset);
  if (UQU.size() == 0) return;
  if (!(team_scale > 0.0)) team_scale = Max(scale);  // max_i Q_ii over the team, once
  coarse_inverse = internal::RefineCoarseInverse(UQU, internal::kRefineCoarseFloor * team_scale);
}

RobotObjective::RobotObjective(const LocalProblem& problem, const RobotView& view, int num_robots,
                               CertificateLink& link)
    : impl_(std::make_unique<Impl>(problem, view, num_robots, link)) {}

RobotObjective::~RobotObjective() = default;

bool RobotObjective::Setup(double delta_relative, std::string* message) {
  std::string why;
  if (internal::FactorShiftedBlock(impl_->problem.Q_aa(), delta_relative, &impl_->factor, &impl_->scale, &why))
    return true;
  if (message) *message = "robot " + std::to_string(impl_->view.robot) + ": " + why;
  return false;
}

void RobotObjective::UseCoarseLevel(int levels) {
  impl_->coarse_levels = std::max(0, levels);
  if (impl_->coarse_levels == 0) impl_->coarse_inverse.resize(0, 0);
}

double RobotObjective::Cost(const Matrix& X_a) {
  ASAPP_CHECK(X_a.cols() == impl_->cols) << "X_a has " << X_a.cols() << " columns, expected " << impl_->cols;
  return impl_->SumScalar(internal::EdgeCost(impl_->WithNeighbours(X_a), impl_->owned, impl_->d, nullptr));
}

double RobotObjective::Linearize(const Matrix& X_a, Matrix* gradient) {
  Impl& m = *impl_;
  ASAPP_CHECK(X_a.cols() == m.cols) << "X_a has " << X_a.cols() << " columns, expected " << m.cols;
  const Matrix Z = m.WithNeighbours(X_a);
  m.X_hat = Z.rightCols(Z.cols() - m.cols);
  const double own_cost = internal::EdgeCost(Z, m.owned, m.d, nullptr);
  internal::RobotLambda(Z, m.incident, m.cols, m.d, &m.M, &m.lambda);
  internal::SubtractLambda(X_a, m.lambda, m.d, &m.M);
  *gradient = 2.0 * m.M;
  m.X_a = X_a;
  const double f = m.SumScalar(own_cost);
  if (m.coarse_levels > 0) m.BuildCoarse();
  return f;
}

void RobotObjective::HessianVectorProduct(const Matrix& V, Matrix* HV) {
  Impl& m = *impl_;
  m.Exchange(V, &m.V_hat);
  internal::CertificateRows(V, m.V_hat, m.problem.Q_aa(), m.Q_sa, m.lambda, m.d, &m.out);
  internal::ProjectTangentInPlace(m.X_a, m.d, &m.out);
  *HV = 2.0 * m.out;
}

void RobotObjective::Precondition(const Matrix& V, Matrix* PV) {
  Impl& m = *impl_;
  m.factor.SolveRight(V, &m.out);
  if (m.coarse_inverse.size() > 0) m.AddCoarseCorrection(V, m.coarse, m.coarse_offset, m.coarse_inverse, &m.out);
  internal::ProjectTangentInPlace(m.X_a, m.d, &m.out);
  *PV = 0.5 * m.out;
}

void RobotObjective::Retract(const Matrix& V, Matrix* X_new) {
  internal::RetractPolar(impl_->X_a, V, impl_->d, X_new);
}

double RobotObjective::Inner(const Matrix& A, const Matrix& B) {
  return impl_->SumScalar(Eigen::Map<const Vector>(A.data(), A.size()).dot(Eigen::Map<const Vector>(B.data(), B.size())));
}

double RobotObjective::Norm(const Matrix& A) { return std::sqrt(std::max(Inner(A, A), 0.0)); }

double RobotObjective::TeamMax(double value) { return impl_->Max(value); }

void RobotObjective::TeamSum(Matrix* m) { impl_->Sum(m); }

double RobotObjective::last_gradient_norm() const { return 2.0 * impl_->M.norm(); }

const Matrix& RobotObjective::last_neighbour_values() const { return impl_->X_hat; }

std::uint64_t RobotObjective::exchanges() const { return impl_->exchanges; }
std::uint64_t RobotObjective::reductions() const { return impl_->reductions; }

}  // namespace asapp
